namespace ClumsyCore;

/// <content>DoUntil: stop conditions polled on the movement's tick slots, as a <see cref="DriveWork"/> of their own.</content>
public sealed partial class DriveTask
{
    /// <summary>The conditions' work, once a condition was added. Written under <see cref="_lock"/>.</summary>
    private ConditionWork? _conditionWork;

    /// <summary>The conditions polled this round (reused; grows only when conditions are added).</summary>
    private ConditionEntry[] _pollBuffer = new ConditionEntry[4];

    /// <summary>
    /// Adds a stop condition, polled every tick independently of the movement: the task stops
    /// (drives zeroed) when it yields true. A condition that ends without yielding true simply stops
    /// being polled. Conditions are numbered 1, 2, … in registration order (after the largest id given so far).
    /// </summary>
    /// <param name="condition">The condition: yields false while the task may go on, true to stop it.</param>
    /// <returns>The condition's id, which <see cref="stopped_reason"/> and <see cref="Wait()"/> report when it fires.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="condition"/> is null.</exception>
    /// <remarks>
    /// A task that is already stopping or has ended — its movement may end on its very first tick,
    /// before the caller gets to <c>DoUntil</c> — has nothing left to stop: the condition is then
    /// not started (never enumerated), the call returns the id it would have had and logs that, and
    /// <see cref="Wait()"/> reports how the task ended. So the seed's
    /// <c>WaitDriveTaskBegin(m).DoUntil(c); Wait()</c> never fails on that race.
    /// </remarks>
    public int DoUntil(IEnumerable<bool> condition) => AddCondition(condition, null);

    /// <summary>Adds a stop condition with an id of the caller's choosing.</summary>
    /// <param name="condition">The condition.</param>
    /// <param name="id">A positive id not used by another condition of this task.</param>
    /// <returns><paramref name="id"/>.</returns>
    /// <exception cref="ArgumentOutOfRangeException"><paramref name="id"/> is zero or negative.</exception>
    /// <exception cref="ArgumentException"><paramref name="id"/> is already used.</exception>
    /// <remarks>On a task that is stopping or has ended the condition is not started; see <see cref="DoUntil(IEnumerable{bool})"/>.</remarks>
    public int DoUntil(IEnumerable<bool> condition, int id)
    {
        ArgumentOutOfRangeException.ThrowIfNegativeOrZero(id);
        return AddCondition(condition, id);
    }

    private int AddCondition(IEnumerable<bool> condition, int? id)
    {
        ArgumentNullException.ThrowIfNull(condition);
        if (_hot.State != (int)DriveTaskState.Running)
        {
            return NotStarted(id);
        }

        IEnumerator<bool> enumerator = condition.GetEnumerator()
            ?? throw new InvalidOperationException($"DriveTask '{Name}': the condition's GetEnumerator() returned null.");
        Exception? refusal = null;
        bool ended = false;
        ConditionWork? started = null;
        int assigned = 0;
        try
        {
            AddUnderLock();
        }
        catch
        {
            enumerator.Dispose(); // the condition could not be added: nothing else will dispose it
            throw;
        }

        void AddUnderLock()
        {
            lock (_lock)
            {
                if (_hot.State != (int)DriveTaskState.Running)
                {
                    ended = true;
                }
                else if (id is int wanted && _conditions.Exists(c => c.Id == wanted))
                {
                    refusal = new ArgumentException($"DriveTask '{Name}' already has a condition with id {wanted}.", nameof(id));
                }
                else
                {
                    // Made first: if it cannot be made, nothing has changed.
                    ConditionWork? fresh = _conditionWork is null ? new ConditionWork(this, NewExecutor(Name + ".conditions")) : null;
                    assigned = id ?? _nextConditionId;
                    _nextConditionId = Math.Max(_nextConditionId, assigned + 1);
                    _conditions.Add(new ConditionEntry(assigned, enumerator));
                    if (Volatile.Read(ref _conditionWatch) == long.MaxValue)
                    {
                        Volatile.Write(ref _conditionWatch, _hot.Clock.Timestamp); // watched from now: its first poll must complete within the timeout
                    }

                    if (_pollBuffer.Length < _conditions.Count)
                    {
                        Array.Resize(ref _pollBuffer, _conditions.Count * 2);
                    }

                    if (fresh is not null)
                    {
                        // The task cannot end before this work has wound up.
                        _pendingWorkers++;
                        started = fresh;
                        Volatile.Write(ref _conditionWork, fresh);
                    }
                }
            }
        }

        if (refusal is not null || ended)
        {
            enumerator.Dispose();
            if (refusal is not null)
            {
                throw refusal;
            }

            return NotStarted(id);
        }

        if (started is null)
        {
            ConditionWork work = _conditionWork!;
            work.Host.Wake(work);
            return assigned;
        }

        try
        {
            started.Host.Add(started);
        }
        catch (Exception ex)
        {
            // Its executor could not start (no thread to be had): the task stops, and the conditions
            // are disposed here, since nothing else will run them.
            started.Abort(ex);
            throw;
        }

        return assigned;
    }

    /// <summary>A condition for a task that is stopping or has ended: not started; the id it would have had, logged.</summary>
    private int NotStarted(int? id)
    {
        int wouldBe;
        lock (_lock)
        {
            wouldBe = id ?? _nextConditionId;
        }

        DriveTaskTelemetry.ConditionAfterEnd(_logger, Name, State, StopReason, wouldBe);
        return wouldBe;
    }

    /// <summary>Copies the live conditions into the poll buffer; -1 once the task is stopping.</summary>
    private int SnapshotLiveConditions()
    {
        lock (_lock)
        {
            if (_hot.State != (int)DriveTaskState.Running)
            {
                return -1;
            }

            int n = 0;
            foreach (ConditionEntry c in _conditions)
            {
                if (!c.Ended)
                {
                    _pollBuffer[n++] = c;
                }
            }

            if (n == 0)
            {
                Volatile.Write(ref _conditionWatch, long.MaxValue); // nothing left to poll: nothing to watch
            }

            return n;
        }
    }

    /// <summary>The first tick slot at or after now and after <paramref name="lastSlot"/>.</summary>
    private long NextConditionSlot(long lastSlot) =>
        Math.Max(lastSlot + 1, ((_hot.Clock.Timestamp - _hot.T0) + _hot.PeriodNs - 1) / _hot.PeriodNs);

    /// <summary>Polls the first <paramref name="n"/> buffered conditions; false once the task is stopping.</summary>
    private bool PollRound(int n)
    {
        int fired = int.MaxValue;
        for (int i = 0; i < n; i++)
        {
            ConditionEntry c = _pollBuffer[i];
            _pollBuffer[i] = null!;
            bool more;
            try
            {
                more = c.Enumerator.MoveNext();
            }
            catch (Exception ex)
            {
                Array.Clear(_pollBuffer, i, n - i);
                TryStop(StopReason.Faulted, -1, ex, $"condition {c.Id} threw");
                return false;
            }

            if (!more)
            {
                c.Ended = true;
            }
            else if (c.Enumerator.Current && c.Id < fired)
            {
                fired = c.Id;
            }
        }

        _hot.Stats.RecordConditionPoll();
        lock (_lock)
        {
            // Under the lock, so a round that ends as a condition is added cannot hide the new one.
            bool live = false;
            foreach (ConditionEntry c in _conditions)
            {
                live |= !c.Ended;
            }

            Volatile.Write(ref _conditionWatch, live ? _hot.Clock.Timestamp : long.MaxValue);
        }

        if (fired != int.MaxValue)
        {
            TryStop(StopReason.ConditionFired, fired, null, $"condition {fired} fired");
            return false;
        }

        return _hot.State == (int)DriveTaskState.Running;
    }

    /// <summary>Disposes every condition exactly once, on the conditions' executor's thread.</summary>
    private void DisposeConditions()
    {
        ConditionEntry[] all;
        lock (_lock)
        {
            all = _conditions.ToArray();
        }

        foreach (ConditionEntry c in all)
        {
            if (c.Disposed)
            {
                continue;
            }

            c.Disposed = true;
            try
            {
                c.Enumerator.Dispose();
            }
            catch (Exception ex)
            {
                Escalate(ex, $"disposing condition {c.Id} threw");
            }
        }
    }

    /// <summary>One stop condition.</summary>
    private sealed class ConditionEntry(int id, IEnumerator<bool> enumerator)
    {
        /// <summary>The id reported when it fires.</summary>
        public int Id { get; } = id;

        /// <summary>The condition's enumerator.</summary>
        public IEnumerator<bool> Enumerator { get; } = enumerator;

        /// <summary>Whether it ended without firing (no longer polled).</summary>
        public bool Ended { get; set; }

        /// <summary>Whether it has been disposed.</summary>
        public bool Disposed { get; set; }
    }

    /// <summary>
    /// The conditions' polls, on the movement's tick slots (after the movement's tick at equal
    /// deadlines), on whichever executor the task has: idle while no condition is live.
    /// </summary>
    private sealed class ConditionWork(DriveTask task, WorkExecutor host) : TaskWork(task, host, (task.Id * 2) + 1)
    {
        /// <summary>The last slot polled.</summary>
        private long _lastSlot = -1;

        /// <summary>The slot the pending deadline belongs to.</summary>
        private long _plannedSlot = -1;

        /// <inheritdoc/>
        protected override string EngineFailure => "the DriveTask engine failed polling conditions";

        /// <inheritdoc/>
        public override long Run(ref long now)
        {
            long result = Poll();
            now = Task._hot.Clock.Timestamp;
            return result;
        }

        /// <inheritdoc/>
        public override long Replan()
        {
            DriveTask t = Task;
            int n = t.SnapshotLiveConditions();
            if (n <= 0)
            {
                return NothingToPoll(n);
            }

            _plannedSlot = t.NextConditionSlot(_lastSlot);
            return t._hot.T0 + (_plannedSlot * t._hot.PeriodNs);
        }

        /// <summary>Polls the live conditions once; returns the next deadline, or finished/idle.</summary>
        private long Poll()
        {
            DriveTask t = Task;
            int n = t.SnapshotLiveConditions();
            if (n <= 0)
            {
                return NothingToPoll(n);
            }

            _lastSlot = _plannedSlot;
            Host.Running = t;
            bool goOn;
            try
            {
                goOn = t.PollRound(n);
            }
            catch (Exception ex)
            {
                t.TryStop(StopReason.Faulted, -1, ex, EngineFailure);
                goOn = false;
            }
            finally
            {
                Host.Running = null;
            }

            return goOn ? Replan() : WindUp();
        }

        /// <summary>No live condition: finished once the task is stopping (-1), idle otherwise (0).</summary>
        private long NothingToPoll(int snapshot) => snapshot < 0 ? WindUp() : Idle;

        /// <inheritdoc/>
        protected override void DisposeIterators() => Task.DisposeConditions();
    }
}
