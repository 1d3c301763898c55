namespace ClumsyCore;

/// <content>DoUntil: stop conditions polled every tick on their own thread.</content>
public sealed partial class DriveTask
{
    /// <summary>Whether the conditions' work was started on the shared scheduler. Under <see cref="_lock"/>.</summary>
    private bool _conditionsStarted;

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
        bool startThread = false;
        int assigned = 0;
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

                if (_scheduler is not null)
                {
                    startThread = _conditionsStarted is false;
                    if (startThread)
                    {
                        _pendingWorkers++;
                        _conditionsStarted = true;
                    }
                }
                else if (_conditionThread is null)
                {
                    startThread = true;
                    _pendingWorkers++;
                    _conditionParticipant = _hot.Clock.AddParticipant(Name + ".conditions");
                    _conditionThread = new Thread(ConditionMain, maxStackSize: 1024 * 1024)
                    {
                        IsBackground = true,
                        Name = Name + ".conditions",
                    };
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

        if (_scheduler is not null)
        {
            WakeSharedConditions(startThread);
        }
        else if (startThread)
        {
            _conditionThread!.Start();
        }
        else
        {
            _conditionWake.Set();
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

    private void ConditionMain()
    {
        _conditionParticipant?.Attach();
        t_current = this;
        if (!_hot.Clock.IsVirtual)
        {
            ThreadTuning.Apply(_priorityAsked); // conditions keep up with the loop they guard
        }

        try
        {
            PollConditions();
        }
        catch (Exception ex)
        {
            TryStop(StopReason.Faulted, -1, ex, "the DriveTask engine failed polling conditions");
        }
        finally
        {
            DisposeConditions();
            t_current = null;
            WorkerDone();
            _conditionParticipant?.Leave();
        }
    }

    /// <summary>Polls every live condition once per tick slot until the task stops.</summary>
    private void PollConditions()
    {
        long lastSlot = -1;
        while (true)
        {
            _conditionWake.Reset();
            int n = SnapshotLiveConditions();
            if (n < 0)
            {
                return;
            }

            if (n == 0)
            {
                _hot.Clock.Wait(_conditionWake);
                continue;
            }

            long slot = NextConditionSlot(lastSlot);
            if (_hot.Clock.WaitUntil(_hot.T0 + (slot * _hot.PeriodNs), _conditionWake))
            {
                continue;
            }

            // A stop decided at this very instant (by the loop, a stopper or DriveStop running before
            // this thread on the same slot) does not wake the wait through the signal: start no new poll.
            if (_hot.State != (int)DriveTaskState.Running)
            {
                return;
            }

            lastSlot = slot;
            if (!PollRound(n))
            {
                return;
            }
        }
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

    /// <summary>Disposes every condition exactly once, on the condition thread.</summary>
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
}
