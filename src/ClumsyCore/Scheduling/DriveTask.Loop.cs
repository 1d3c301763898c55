namespace ClumsyCore;

/// <content>The loop thread: fixed-rate ticks of the movement on absolute deadlines.</content>
public sealed partial class DriveTask
{
    /// <summary>At most one overrun log message per this many nanoseconds.</summary>
    private const long OverrunLogIntervalNs = 1_000_000_000;

    private void LoopMain()
    {
        _loopParticipant?.Attach();
        t_current = this;
        try
        {
            GrantedPriority granted = _clock.IsVirtual ? GrantedPriority.Virtual : ThreadTuning.Apply(_priorityAsked);
            _stats.SetPriority(granted);
            DriveTaskTelemetry.PriorityResult(_logger, Name, _priorityAsked, granted);
            RunTicks();
        }
        catch (Exception ex)
        {
            TryStop(StopReason.Faulted, -1, ex, "the DriveTask engine failed");
        }
        finally
        {
            if (_state == (int)DriveTaskState.Running)
            {
                TryStop(StopReason.Faulted, -1, new InvalidOperationException($"DriveTask '{Name}': the loop ended without a stop."), "the loop ended without a stop");
            }

            DisposeMovement();
            t_current = null;
            WorkerDone();
            _loopParticipant?.Leave();
        }
    }

    /// <summary>Ticks until the movement ends, throws, or the task is stopped.</summary>
    private void RunTicks()
    {
        long k = 0;
        while (true)
        {
            long deadline = _t0 + (k * _periodNs);
            if (_clock.WaitUntilSpinning(deadline, _interrupt, _spinNs) || _state != (int)DriveTaskState.Running)
            {
                return;
            }

            long start = _clock.Timestamp;
            if (!TickOnce(ref k, ref start))
            {
                return;
            }
        }
    }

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
        long period = _periodNs;
        long t0 = _t0;
        long deadline = t0 + (k * period);
        long start = now;
        bool more;
        try
        {
            more = _movement!.MoveNext();
        }
        catch (Exception ex)
        {
            now = _clock.Timestamp;
            _stats.RecordTick(k, start - deadline, now - start);
            TryStop(StopReason.Faulted, -1, ex, $"the movement threw on tick {k}");
            now = _clock.Timestamp;
            return false;
        }

        long end = _clock.Timestamp;
        now = end;
        Volatile.Write(ref _lastCycle, end);
        _stats.RecordTick(k, start - deadline, end - start);
        bool listened = false;
        if (DriveTaskTelemetry.Ticks.Enabled)
        {
            // Guarded: with no listener, Add is not free, and it runs on every tick of every task.
            DriveTaskTelemetry.Ticks.Add(1);
            listened = true;
        }

        if (k > 0 && DriveTaskTelemetry.Lateness.Enabled)
        {
            DriveTaskTelemetry.Lateness.Record((start - deadline) / 1e3);
            listened = true;
        }

        if (listened)
        {
            // A meter listener runs its callbacks here: the next tick on a shared worker starts after them.
            now = _clock.Timestamp;
        }

        if (!more)
        {
            if (k == 0)
            {
                DriveTaskTelemetry.NeverYielded(_logger, Name);
            }

            TryStop(StopReason.Completed, 0, null, "the movement ended");
            now = _clock.Timestamp;
            return false;
        }

        long next = k + 1;
        long nextDeadline = t0 + (next * period);
        if (end > nextDeadline)
        {
            // Overran: resume at the first slot at or after now, in phase; no catch-up burst.
            long slot = ((end - t0) + period - 1) / period;
            OnOverrun(k, end - nextDeadline, slot - next, end);
            now = _clock.Timestamp;
            next = slot;
        }

        k = next;
        return true;
    }

    private void OnOverrun(long tick, long overByNs, long missedSlots, long now)
    {
        _stats.RecordOverrun(missedSlots);
        DriveTaskTelemetry.Overruns.Add(1);
        _overrunCount++;
        if (now - _lastOverrunLog >= OverrunLogIntervalNs || _lastOverrunLog == long.MinValue)
        {
            DriveTaskTelemetry.Overrun(_logger, Name, _periodNs / 1e6, tick, overByNs / 1e3, _overrunCount, _overrunsNotLogged);
            _lastOverrunLog = now;
            _overrunsNotLogged = 0;
        }
        else
        {
            _overrunsNotLogged++;
        }
    }

    /// <summary>Disposes the movement's enumerator (runs its finally blocks) exactly once, on the loop thread.</summary>
    private void DisposeMovement()
    {
        try
        {
            _movement?.Dispose();
        }
        catch (Exception ex)
        {
            Escalate(ex, "disposing the movement (its finally block) threw");
        }
    }
}
