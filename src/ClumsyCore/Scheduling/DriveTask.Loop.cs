namespace ClumsyCore;

/// <content>The movement: fixed-rate ticks on absolute deadlines, as a <see cref="DriveWork"/> its executor runs.</content>
public sealed partial class DriveTask
{
    /// <summary>What every tick reads and writes (see <see cref="TickState"/>).</summary>
    private TickState _hot;

    /// <summary>
    /// The fields every tick reads or writes, kept side by side: the runtime lays out a class's fields
    /// by kind (references, then 64-bit values, then 32-bit ones), which spread these over five cache
    /// lines of the task; a struct keeps them within two, which is what a shared worker running
    /// 10,000 tasks a tick at a time waits for.
    /// </summary>
    private struct TickState
    {
        /// <summary>The movement's enumerator.</summary>
        public IEnumerator<bool>? Movement;

        /// <summary>The tick statistics.</summary>
        public TickRecorder Stats;

        /// <summary>The clock the task runs on.</summary>
        public DriveClock Clock;

        /// <summary>The tick period in nanoseconds.</summary>
        public long PeriodNs;

        /// <summary>The timestamp of the first deadline.</summary>
        public long T0;

        /// <summary>When the last control cycle (movement <c>MoveNext()</c>) completed; <c>t0</c> before the first.</summary>
        public long LastCycle;

        /// <summary>The index of the movement's next tick (its executor's thread only).</summary>
        public long NextTick;

        /// <summary>
        /// Ticks after the first whose lateness and MoveNext duration were both 0 (on a virtual clock,
        /// every tick that neither waits in MoveNext nor runs late under a scheduler's tolerance):
        /// counted here, beside the rest of a tick's state, instead of in the recorder;
        /// <see cref="TickRecorder.Snapshot"/> adds them back. Movement thread only.
        /// </summary>
        public long ZeroTicks;

        /// <summary>The lifecycle state, as an int for volatile access.</summary>
        public volatile int State;
    }

    /// <summary>Records one tick's lateness and duration; the movement's thread only.</summary>
    private void RecordTick(long k, long lateness, long duration)
    {
        if (lateness <= 0 && duration <= 0 && k != 0)
        {
            Volatile.Write(ref _hot.ZeroTicks, _hot.ZeroTicks + 1);
        }
        else
        {
            _hot.Stats.RecordTick(k, lateness, duration);
        }
    }

    /// <summary>At most one overrun log message per this many nanoseconds.</summary>
    private const long OverrunLogIntervalNs = 1_000_000_000;

    /// <summary>
    /// Runs tick <paramref name="k"/>, whose deadline has come: one <c>MoveNext()</c>, statistics,
    /// and the next tick's index (the next slot in phase after an overrun). Returns false when the
    /// movement ended or threw (the stop is already decided).
    /// </summary>
    /// <param name="k">The tick's index; set to the next tick's.</param>
    /// <param name="now">
    /// On entry, the clock read just before the call (the tick's start); on return, the clock read
    /// when <c>MoveNext()</c> returned. A shared worker running many ticks back to back passes one
    /// tick's end as the next one's start, so that each tick costs one clock read, not two.
    /// </param>
    private bool TickOnce(ref long k, ref long now)
    {
        long period = _hot.PeriodNs;
        long t0 = _hot.T0;
        long deadline = t0 + (k * period);
        long start = now;
        bool more;
        try
        {
            more = _hot.Movement!.MoveNext();
        }
        catch (Exception ex)
        {
            return FailTick(k, deadline, start, ex, "the movement threw", ref now);
        }

        if (more && _listener is { } listener)
        {
            try
            {
                listener.OnCycle(this); // the drive outputs' keep-alive, inside the tick
            }
            catch (Exception ex)
            {
                return FailTick(k, deadline, start, ex, "the drive output's keep-alive failed", ref now);
            }
        }

        long end = _hot.Clock.Timestamp;
        now = end;
        Volatile.Write(ref _hot.LastCycle, end);
        RecordTick(k, start - deadline, end - start);
        bool listened = false;
        if (DriveTaskTelemetry.Ticks.Enabled)
        {
            // Guarded: with no listener, Add is not free, and it runs on every tick of every task.
            // The tags are the task's own array, made once: nothing here allocates.
            DriveTaskTelemetry.Ticks.Add(1, _tags);
            listened = true;
        }

        if (k > 0 && DriveTaskTelemetry.Lateness.Enabled)
        {
            DriveTaskTelemetry.Lateness.Record((start - deadline) / 1e9, _tags);
            listened = true;
        }

        if (DriveTaskTelemetry.Duration.Enabled)
        {
            DriveTaskTelemetry.Duration.Record((end - start) / 1e9, _tags);
            listened = true;
        }

        if (listened)
        {
            // A meter listener runs its callbacks here: the next tick on a shared worker starts after them.
            now = _hot.Clock.Timestamp;
        }

        if (!more)
        {
            if (k == 0)
            {
                DriveTaskTelemetry.NeverYielded(_logger, Name);
            }

            TryStop(StopReason.Completed, 0, null, "the movement ended");
            now = _hot.Clock.Timestamp;
            return false;
        }

        long next = k + 1;
        long nextDeadline = t0 + (next * period);
        if (end > nextDeadline)
        {
            // Overran: resume at the first slot at or after now, in phase; no catch-up burst.
            long slot = ((end - t0) + period - 1) / period;
            OnOverrun(k, end - nextDeadline, slot - next, end);
            now = _hot.Clock.Timestamp;
            next = slot;
        }

        k = next;
        return true;
    }

    /// <summary>Records tick <paramref name="k"/> and faults the task with <paramref name="ex"/>; returns false (no next tick).</summary>
    private bool FailTick(long k, long deadline, long start, Exception ex, string what, ref long now)
    {
        now = _hot.Clock.Timestamp;
        RecordTick(k, start - deadline, now - start);
        TryStop(StopReason.Faulted, -1, ex, $"{what} on tick {k}");
        now = _hot.Clock.Timestamp;
        return false;
    }

    private void OnOverrun(long tick, long overByNs, long missedSlots, long now)
    {
        _hot.Stats.RecordOverrun(missedSlots);
        DriveTaskTelemetry.Overruns.Add(1, _tags);
        _overrunCount++;
        if (now - _lastOverrunLog >= OverrunLogIntervalNs || _lastOverrunLog == long.MinValue)
        {
            DriveTaskTelemetry.Overrun(_logger, Name, _hot.PeriodNs / 1e6, tick, overByNs / 1e3, _overrunCount, _overrunsNotLogged);
            _lastOverrunLog = now;
            _overrunsNotLogged = 0;
        }
        else
        {
            _overrunsNotLogged++;
        }
    }

    /// <summary>Disposes the movement's enumerator (runs its finally blocks) exactly once, on its executor's thread.</summary>
    private void DisposeMovement()
    {
        try
        {
            _hot.Movement?.Dispose();
        }
        catch (Exception ex)
        {
            Escalate(ex, "disposing the movement (its finally block) threw");
        }
    }

    /// <summary>
    /// The movement's ticks, one per <see cref="Run"/>, on whichever executor the task has (its own
    /// thread, or a shared worker): every way a movement ends winds up here, in <see cref="TaskWork.WindUp"/>.
    /// </summary>
    private sealed class MovementWork(DriveTask task, WorkExecutor host) : TaskWork(task, host, task.Id * 2)
    {
        /// <summary>Whether the executor's priority has been recorded.</summary>
        private bool _started;

        /// <inheritdoc/>
        protected override string EngineFailure => "the DriveTask engine failed";

        /// <inheritdoc/>
        public override long SpinNs => Task._spin?.Ns ?? 0;

        /// <inheritdoc/>
        public override void ObserveWake(long overshootNs) => Task._spin?.Observe(overshootNs);

        /// <inheritdoc/>
        public override long Run(ref long now)
        {
            DriveTask t = Task;
            Host.Running = t;
            try
            {
                Begin();
                if (t._hot.State == (int)DriveTaskState.Running && t.TickOnce(ref t._hot.NextTick, ref now) && t._hot.State == (int)DriveTaskState.Running)
                {
                    return t._hot.T0 + (t._hot.NextTick * t._hot.PeriodNs);
                }
            }
            catch (Exception ex)
            {
                t.TryStop(StopReason.Faulted, -1, ex, EngineFailure);
            }
            finally
            {
                Host.Running = null;
            }

            long result = WindUp();
            now = t._hot.Clock.Timestamp;
            return result;
        }

        /// <inheritdoc/>
        public override long Replan()
        {
            Begin();
            DriveTask t = Task;
            return t._hot.State == (int)DriveTaskState.Running ? t._hot.T0 + (t._hot.NextTick * t._hot.PeriodNs) : WindUp();
        }

        /// <summary>Records what priority the executor's thread got, once.</summary>
        private void Begin()
        {
            if (_started)
            {
                return;
            }

            _started = true;
            DriveTask t = Task;
            t._hot.Stats.SetPriority(Host.Granted);
            if (!Host.IsShared)
            {
                DriveTaskTelemetry.PriorityResult(t._logger, t.Name, t._priorityAsked, Host.Granted);
            }
        }

        /// <inheritdoc/>
        protected override void DisposeIterators() => Task.DisposeMovement();
    }
}
