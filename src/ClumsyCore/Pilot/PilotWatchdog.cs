namespace ClumsyCore;

/// <summary>
/// A pilot's watchdog thread: sleeps until the moment one of the pilot's rules could first hold,
/// then runs <see cref="PilotBase.SecurityCheck"/>; woken to plan again whenever what it watches
/// changes (a task starts or ends, a write with no task, the timeout changes).
/// </summary>
/// <remarks>
/// <para>Started by <see cref="Start"/> — the pilot calls it when there is first something to watch (a
/// writer registered, a task starting), not from its base constructor: a pilot with nothing to
/// watch has no watchdog thread. (A derived constructor that adds a drive starts it then, before the
/// rest of that constructor runs; the watchdog reads only the writers and the pilot's own state.) <see cref="Start"/> and <see cref="Wake"/> may be
/// called from any thread, any number of times; <see cref="Stop"/> ends the thread for good and waits
/// for it (unless called on it).</para>
/// <para>It asks for a priority above the loops' (<see cref="ThreadTuning.ApplyWatchdog"/>), so a
/// movement spinning in <c>MoveNext()</c> cannot starve the thread that stops it. It never touches an
/// iterator, and a check that throws is logged and the watchdog goes on.</para>
/// </remarks>
internal sealed class PilotWatchdog
{
    /// <summary>The pilot watched.</summary>
    private readonly PilotBase _pilot;

    /// <summary>Wakes the thread to plan again.</summary>
    private readonly ClockSignal _wake;

    /// <summary>Set by the thread as its last act, so <see cref="Stop"/> can wait for it on the clock.</summary>
    private readonly ClockSignal _exited;

    /// <summary>Guards starting and stopping.</summary>
    private readonly Lock _lock = new();

    /// <summary>The thread, once started.</summary>
    private Thread? _thread;

    /// <summary>Whether the watchdog has been stopped for good.</summary>
    private volatile bool _stopped;

    /// <summary>When the watchdog last stopped the vehicle; a writer that could not be zeroed is retried one timeout later, not at once.</summary>
    private long _lastStop = long.MinValue;

    /// <summary>Creates the watchdog of <paramref name="pilot"/>; its thread starts with <see cref="Start"/>.</summary>
    /// <param name="pilot">The pilot.</param>
    public PilotWatchdog(PilotBase pilot)
    {
        _pilot = pilot;
        _wake = pilot.Clock.CreateSignal();
        _exited = pilot.Clock.CreateSignal();
    }

    /// <summary>Whether its thread has been started.</summary>
    public bool IsStarted => Volatile.Read(ref _thread) is not null;

    /// <summary>When the watchdog last stopped the vehicle, on the pilot's clock; <see cref="long.MinValue"/> before.</summary>
    public long LastStop
    {
        get => Volatile.Read(ref _lastStop);
        set => Volatile.Write(ref _lastStop, value);
    }

    /// <summary>Starts the thread, once; does nothing after <see cref="Stop"/>.</summary>
    public void Start()
    {
        if (Volatile.Read(ref _thread) is not null)
        {
            return;
        }

        lock (_lock)
        {
            if (_thread is null && !_stopped)
            {
                Volatile.Write(ref _thread, _pilot.Clock.StartThread($"{_pilot.Name}.SecurityCheck", Main));
            }
        }
    }

    /// <summary>Has the thread plan again.</summary>
    public void Wake() => _wake.Set();

    /// <summary>Ends the thread for good and, unless called on it, waits for it to end.</summary>
    /// <param name="wait">Whether to wait for the thread (false from a finalizer).</param>
    public void Stop(bool wait)
    {
        Thread? thread;
        lock (_lock)
        {
            _stopped = true;
            thread = _thread;
        }

        _wake.Set();
        if (wait && thread is not null && !ReferenceEquals(Thread.CurrentThread, thread))
        {
            // Wait on the clock first: on a virtual clock the watchdog needs its turn to see the flag.
            _pilot.Clock.Wait(_exited);
            thread.Join();
        }
    }

    private void Main()
    {
        if (!_pilot.Clock.IsVirtual)
        {
            ThreadTuning.ApplyWatchdog();
        }

        try
        {
            Loop();
        }
        finally
        {
            _exited.Set();
        }
    }

    private void Loop()
    {
        while (!_stopped)
        {
            _wake.Reset();
            if (_stopped)
            {
                break;
            }

            long deadline = NextCheck();
            bool woken = deadline == long.MaxValue ? WaitForWake() : _pilot.Clock.WaitUntil(deadline, _wake);
            if (woken || _stopped)
            {
                continue;
            }

            try
            {
                _pilot.SecurityCheck();
            }
            catch (Exception ex)
            {
                PilotLog.WatchdogFailed(_pilot.Logger, _pilot.Name, ex);
            }
        }
    }

    private bool WaitForWake()
    {
        _pilot.Clock.Wait(_wake);
        return true;
    }

    /// <summary>When rule (a) or (b) could first hold, given what is known now.</summary>
    private long NextCheck()
    {
        (DriveTask? task, IDriveWriter[] writers, long timeoutNs) = _pilot.Observe();
        if (task is { State: DriveTaskState.Running })
        {
            return DriveClock.SaturatingAdd(Math.Min(task.LastCycleTimestamp, task.ConditionWatchTimestamp), timeoutNs);
        }

        // A writer still non-zero after the watchdog's last stop failed to zero: retry one timeout
        // after that attempt, not at once (which would spin the watchdog and flood the log).
        long lastStop = LastStop;
        long next = long.MaxValue;
        bool foreignWriter = false;
        foreach (IDriveWriter w in writers)
        {
            foreignWriter |= w is not DriveWriter;
            if (!PilotBase.SafeIsZero(w))
            {
                next = Math.Min(next, DriveClock.SaturatingAdd(Math.Max(w.LastWriteTimestamp, lastStop), timeoutNs));
            }
        }

        // Writers that do not derive from DriveWriter cannot wake the watchdog when they are
        // written: look at them at least once a timeout.
        if (foreignWriter)
        {
            next = Math.Min(next, DriveClock.SaturatingAdd(_pilot.Clock.Timestamp, timeoutNs));
        }

        return next;
    }
}
