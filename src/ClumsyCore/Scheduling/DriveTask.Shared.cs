namespace ClumsyCore;

/// <content>Running on a shared <see cref="DriveTaskScheduler"/> instead of dedicated threads.</content>
public sealed partial class DriveTask
{
    /// <summary>The movement's work on the shared worker.</summary>
    private MovementWork? _movementWork;

    /// <summary>The conditions' work on the shared worker, once a condition was added.</summary>
    private ConditionWork? _conditionWork;

    /// <summary>The scheduler this task runs on, or null when it has its own threads.</summary>
    public DriveTaskScheduler? Scheduler { get; private set; }

    /// <summary>Starts the movement on the shared scheduler (instead of a thread).</summary>
    private void StartShared(DriveTaskScheduler scheduler, DriveTaskScheduler.Worker worker)
    {
        Scheduler = scheduler;
        _movementWork = new MovementWork(this);
        _hot.Worker = worker; // before Add: the worker may run the first tick at once, and it reads this
        try
        {
            worker.Add(_movementWork, _hot.T0);
        }
        catch
        {
            _hot.Worker = null;
            Scheduler = null;
            throw;
        }
    }

    /// <summary>Adds (or wakes) the conditions' work on the shared worker. Call outside the lock.</summary>
    private void WakeSharedConditions(bool first)
    {
        if (first)
        {
            Volatile.Write(ref _conditionWork, new ConditionWork(this));
        }

        _hot.Worker!.Urgent(Volatile.Read(ref _conditionWork)!);
    }

    /// <summary>After a stop was decided: have the shared worker wind the task up now.</summary>
    private void WakeSharedForStop()
    {
        if (_hot.Worker is null)
        {
            return;
        }

        _hot.Worker.Urgent(_movementWork!);
        if (Volatile.Read(ref _conditionWork) is { } c)
        {
            _hot.Worker.Urgent(c);
        }
    }

    /// <summary>Throws when waiting would block the shared worker this task needs.</summary>
    private void ThrowIfSharedWorkerThread(string what)
    {
        if (_hot.Worker is not null && _hot.Worker.IsCurrentThread)
        {
            throw new InvalidOperationException(
                $"DriveTask '{Name}': {what}() was called on the shared scheduler worker that runs it, which would wait for itself forever.");
        }
    }

    /// <summary>The movement's ticks on a shared worker.</summary>
    private sealed class MovementWork(DriveTask task) : DriveTaskScheduler.Work(task, 0)
    {
        /// <summary>Whether the worker's priority has been recorded.</summary>
        private bool _started;

        public override long Run(ref long now)
        {
            DriveTask t = Task;
            t._hot.Worker!.Running = t;
            try
            {
                if (!_started)
                {
                    _started = true;
                    t._hot.Stats.SetPriority(t._hot.Worker!.Granted);
                }

                if (t._hot.State == (int)DriveTaskState.Running && t.TickOnce(ref t._hot.SharedTick, ref now) && t._hot.State == (int)DriveTaskState.Running)
                {
                    return t._hot.T0 + (t._hot.SharedTick * t._hot.PeriodNs);
                }
            }
            catch (Exception ex)
            {
                t.TryStop(StopReason.Faulted, -1, ex, "the DriveTask engine failed");
            }
            finally
            {
                t._hot.Worker!.Running = null;
            }

            long result = Finish();
            now = t._hot.Clock.Timestamp;
            return result;
        }

        public override long Replan()
        {
            DriveTask t = Task;
            return t._hot.State == (int)DriveTaskState.Running ? t._hot.T0 + (t._hot.SharedTick * t._hot.PeriodNs) : Finish();
        }

        private long Finish()
        {
            DriveTask t = Task;
            t._hot.Worker!.Running = t;
            try
            {
                t.DisposeMovement();
            }
            finally
            {
                t._hot.Worker!.Running = null;
                t.WorkerDone();
            }

            return Finished;
        }
    }

    /// <summary>The conditions' polls on a shared worker, on the movement's slots.</summary>
    private sealed class ConditionWork(DriveTask task) : DriveTaskScheduler.Work(task, 1)
    {
        public override long Run(ref long now)
        {
            long result = Poll();
            now = Task._hot.Clock.Timestamp;
            return result;
        }

        /// <summary>The last slot polled.</summary>
        private long _lastSlot = -1;

        /// <summary>The slot the pending deadline belongs to.</summary>
        private long _plannedSlot = -1;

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
            t._hot.Worker!.Running = t;
            bool goOn;
            try
            {
                goOn = t.PollRound(n);
            }
            catch (Exception ex)
            {
                t.TryStop(StopReason.Faulted, -1, ex, "the DriveTask engine failed polling conditions");
                goOn = false;
            }
            finally
            {
                t._hot.Worker!.Running = null;
            }

            return goOn ? Replan() : Finish();
        }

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

        /// <summary>No live condition: finished once the task is stopping (-1), idle otherwise (0).</summary>
        private long NothingToPoll(int snapshot) => snapshot < 0 ? Finish() : Idle;

        private long Finish()
        {
            DriveTask t = Task;
            t._hot.Worker!.Running = t;
            try
            {
                t.DisposeConditions();
            }
            finally
            {
                t._hot.Worker!.Running = null;
                t.WorkerDone();
            }

            return Finished;
        }
    }
}
