using Microsoft.Extensions.Logging;

namespace ClumsyCore;

/// <summary>
/// The vehicle context a movement drives through: its drive outputs (<see cref="IDriveWriter"/>s,
/// the first <see cref="DObject"/>), its pose and obstacle readers, the DriveTask running on it,
/// <see cref="DriveStop"/>, and the <see cref="SecurityCheck"/> watchdog on its own thread.
/// </summary>
/// <remarks>
/// <para><b>One task at a time.</b> One DriveTask drives a pilot at a time; starting another while
/// one runs fails at once with an error naming the running task. Several pilots (a simulated
/// fleet) can live in one process, each with its own DriveTask.</para>
/// <para><b>Stops.</b> On every stop other than a normal end, the pilot zeroes every registered
/// writer before the DriveTask's loop is even woken, and refuses every later write of that task
/// (through <see cref="DriveWriter"/>) until it has ended. Writers are zeroed side by side, each on a
/// lane of its own: one whose <c>Zero()</c> throws or hangs is reported
/// (<see cref="DriveStoppedException.ZeroingFailure"/>, the <see cref="AggregateException"/> of
/// <see cref="DriveStop"/>) and every other writer is still zeroed, within <see cref="Timeout"/>. Nothing
/// is logged before the drives are zeroed, and a log sink that throws is ignored.</para>
/// <para><b>Outputs.</b> A drive with an <see cref="IDriveOutput"/> attached gets every accepted
/// command and every zeroing pushed to it, and a keep-alive on every control cycle of a running
/// DriveTask. A DriveTask that does not drive this pilot cannot write its drives.</para>
/// <para><b>Watchdog.</b> Started when the pilot first has something to watch (a writer registered, a task starting), it calls <see cref="DriveStop"/> when (a) a DriveTask
/// runs and its last completed control cycle — or the last completed poll of its stop conditions — is
/// <see cref="Timeout"/> old, or (b) no DriveTask runs and a writer has held a non-zero command for
/// <see cref="Timeout"/>. A task is watched with the timeout in force when it started. It runs on its own thread, so
/// it works while a movement is blocked inside <c>MoveNext()</c>; it never touches the iterator.</para>
/// <para><b>Threads.</b> Every public member may be called from any thread. Readers
/// (<see cref="ReadPose"/>, <see cref="ReadObstacle"/>) are called from the task's threads and must be
/// thread-safe. Dispose stops the vehicle and the watchdog.</para>
/// </remarks>
public abstract class PilotBase : IDriveTaskListener, IDisposable
{
    /// <summary>The process's default pilot.</summary>
    private static PilotBase? s_default;

    /// <summary>The writers, in registration order. Under <see cref="GateLock"/>.</summary>
    private readonly List<IDriveWriter> _writers = [];

    /// <summary>The drives created by <see cref="AddDrive"/>. Under <see cref="GateLock"/>.</summary>
    private readonly List<DObject> _drives = [];

    /// <summary>The watchdog, started when there is first something to watch.</summary>
    private readonly PilotWatchdog _watchdog;

    /// <summary>Where to log.</summary>
    private readonly ILogger _logger;

    /// <summary>Where the pilot and its watchdog log (never throws).</summary>
    internal ILogger Logger => _logger;

    /// <summary>The DriveTask driving this pilot, if any. Under <see cref="GateLock"/>.</summary>
    private DriveTask? _current;

    /// <summary>Whether writes are refused because the current task is stopping. Written under <see cref="GateLock"/>; read by writers under their own lock.</summary>
    private volatile bool _writesBlocked;

    /// <summary>The watchdog timeout the current task is watched with (fixed when it started), ns. Under <see cref="GateLock"/>.</summary>
    private long _taskTimeoutNs;

    /// <summary>The task whose stop already zeroed the drives (DriveStop, the watchdog), so its OnStopping need not again. Under <see cref="GateLock"/>.</summary>
    private DriveTask? _zeroedForStop;

    /// <summary>The drives with an output attached, for the per-cycle keep-alive.</summary>
    private DObject[] _outputDrives = [];

    /// <summary>Zeroes the writers side by side.</summary>
    private readonly ZeroingLanes _lanes;

    /// <summary>Whether the pilot has been disposed.</summary>
    private volatile bool _disposed;

    /// <summary>Writes refused because a stop was in progress.</summary>
    private long _refusedWrites;

    /// <summary>How many times the watchdog stopped the vehicle.</summary>
    private long _watchdogStops;

    /// <summary>How many times the drives were zeroed.</summary>
    private long _zeroings;

    /// <summary>The timeout override in ms, or 0 for <see cref="Configuration.conf"/>'s.</summary>
    private int _timeoutOverrideMs;

    /// <summary>Creates the pilot; its watchdog starts when the first writer is registered or the first task starts.</summary>
    /// <param name="name">A name for logs and errors.</param>
    /// <param name="clock">The clock its DriveTasks and watchdog run on.</param>
    /// <param name="logger">Where to log; null for nowhere.</param>
    /// <exception cref="ArgumentNullException"><paramref name="clock"/> is null.</exception>
    /// <exception cref="ArgumentException"><paramref name="name"/> is empty.</exception>
    protected PilotBase(string name, DriveClock clock, ILogger? logger = null)
    {
        ArgumentException.ThrowIfNullOrWhiteSpace(name);
        ArgumentNullException.ThrowIfNull(clock);
        Name = name;
        Clock = clock;
        _logger = GuardedLogger.Guard(logger);
        _lanes = new ZeroingLanes(name);
        _watchdog = new PilotWatchdog(this);
        AppDomain.CurrentDomain.ProcessExit += OnProcessExit;
    }

    /// <summary>
    /// The pilot that movements without an explicit pilot drive (the seed's
    /// <c>new SteeringLineFollowing { … }.Follow()</c>), and that unbound iterators run under.
    /// </summary>
    public static PilotBase? Default
    {
        get => Volatile.Read(ref s_default);
        set
        {
            Volatile.Write(ref s_default, value);
            DriveTask.DefaultListener = value;
        }
    }

    /// <summary>The pilot's name.</summary>
    public string Name { get; }

    /// <summary>The clock its DriveTasks and watchdog run on.</summary>
    public DriveClock Clock { get; }

    /// <summary>The first drive (<see cref="AddDrive"/>), which the built-in movements command.</summary>
    /// <exception cref="InvalidOperationException">The pilot has no drive.</exception>
    public DObject DObject
    {
        get
        {
            lock (GateLock)
            {
                return _drives.Count > 0
                    ? _drives[0]
                    : throw new InvalidOperationException($"Pilot '{Name}' has no drive; call AddDrive first.");
            }
        }
    }

    /// <summary>Every registered drive output.</summary>
    public IReadOnlyList<IDriveWriter> Writers
    {
        get
        {
            lock (GateLock)
            {
                return _writers.ToArray();
            }
        }
    }

    /// <summary>The DriveTask driving this vehicle now, or null.</summary>
    public DriveTask? CurrentTask
    {
        get
        {
            lock (GateLock)
            {
                return _current;
            }
        }
    }

    /// <summary>
    /// The watchdog timeout for tasks started from now on, and for the no-task rule (b). Default:
    /// <see cref="Configuration.DriveTaskTimeout"/> in force now. Set a positive value to override it
    /// for this pilot (1 ms – 60 s), or <see cref="TimeSpan.Zero"/> to follow the configuration again.
    /// A running task keeps the timeout it started with, whatever the configuration or this property
    /// says later.
    /// </summary>
    /// <exception cref="ArgumentOutOfRangeException">Negative or above 60 s.</exception>
    public TimeSpan Timeout
    {
        get
        {
            int ms = Volatile.Read(ref _timeoutOverrideMs);
            return TimeSpan.FromMilliseconds(ms > 0 ? ms : Configuration.conf.DriveTaskTimeout);
        }

        set
        {
            if (value < TimeSpan.Zero || value > TimeSpan.FromSeconds(60))
            {
                throw new ArgumentOutOfRangeException(nameof(value), value, "The watchdog timeout must be between 1 ms and 60 s (or zero for the configuration's).");
            }

            Volatile.Write(ref _timeoutOverrideMs, (int)Math.Ceiling(value.TotalMilliseconds));
            _watchdog.Wake();
        }
    }

    /// <summary>Writes refused because a stop was in progress (the late writes that did not reach a drive).</summary>
    public long RefusedWrites => Interlocked.Read(ref _refusedWrites);

    /// <summary>How many times the watchdog stopped the vehicle.</summary>
    public long WatchdogStops => Interlocked.Read(ref _watchdogStops);

    /// <summary>
    /// The timeout the watchdog applies now: the running task's (fixed when it started), or
    /// <see cref="Timeout"/> when no task runs.
    /// </summary>
    public TimeSpan WatchedTimeout => DriveClock.ToTimeSpan(WatchedTimeoutNs);

    /// <summary>As <see cref="WatchedTimeout"/>, ns, without copying the writers (for the write path).</summary>
    internal long WatchedTimeoutNs
    {
        get
        {
            lock (GateLock)
            {
                return TimeoutNsUnderGate();
            }
        }
    }

    /// <summary>How many times every drive was zeroed.</summary>
    public long Zeroings => Interlocked.Read(ref _zeroings);

    /// <summary>Whether the pilot has been disposed.</summary>
    public bool IsDisposed => _disposed;

    DriveClock IDriveTaskListener.Clock => Clock;

    /// <summary>The lock every write and zeroing of this pilot's drives takes.</summary>
    internal Lock GateLock { get; } = new();

    /// <summary>Reads the vehicle's pose. Called from DriveTask threads; must be thread-safe.</summary>
    /// <returns>The latest pose.</returns>
    public abstract Pose ReadPose();

    /// <summary>Reads the distance to the nearest obstacle along the direction of travel. Thread-safe.</summary>
    /// <returns>The latest reading; <c>Valid = false</c> when there is none.</returns>
    public abstract ObstacleReading ReadObstacle();

    /// <summary>
    /// The distance from the rear axle (the pose's reference point) to the steered drive wheel, mm,
    /// which steering movements use unless told otherwise. Default 1000; override with the vehicle's geometry.
    /// </summary>
    public virtual double Wheelbase => 1000;

    /// <summary>Reads the measured steering angle of the first drive, in radians. Default: the commanded angle.</summary>
    /// <returns>rad.</returns>
    public virtual double ReadSteeringAngle() => DObject.Read().Angle;

    /// <summary>
    /// Reads the odometry: the pose the wheel and steering encoders integrate, in the odometry's own
    /// frame (it drifts, but it is smooth and free of the localisation's noise and jumps), for speed and
    /// standstill measurements. Thread-safe. Default: none.
    /// </summary>
    /// <param name="odometry">The odometry pose, time-stamped, when there is one.</param>
    /// <returns>False when the vehicle has no odometry to offer (the default).</returns>
    public virtual bool TryReadOdometry(out Pose odometry)
    {
        odometry = default;
        return false;
    }

    /// <summary>
    /// Binds a movement or condition written as a plain iterator to this pilot, so a DriveTask runs it
    /// on this vehicle — its clock, its watchdog, its drives zeroed on a stop — rather than on
    /// <see cref="Default"/>. Built-in movements take <see cref="MovementDefinition.Pilot"/> instead.
    /// </summary>
    /// <param name="sequence">The iterator.</param>
    /// <returns>The same sequence, bound to this pilot.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="sequence"/> is null.</exception>
    public IEnumerable<bool> Bind(IEnumerable<bool> sequence)
    {
        ArgumentNullException.ThrowIfNull(sequence);
        return new BoundSequence(this, sequence);
    }

    /// <summary>Adds a steering-wheel drive and registers it as a writer.</summary>
    /// <param name="name">The drive's name.</param>
    /// <returns>The drive's commanded state.</returns>
    public DObject AddDrive(string name = "drive")
    {
        ObjectDisposedException.ThrowIf(_disposed, this);
        var d = new DObject(this, name);
        lock (GateLock)
        {
            _drives.Add(d);
        }

        return d;
    }

    /// <summary>Registers a drive output so that <see cref="DriveStop"/> and the watchdog zero it.</summary>
    /// <param name="writer">The writer.</param>
    /// <exception cref="ArgumentNullException"><paramref name="writer"/> is null.</exception>
    /// <exception cref="ArgumentException">It is registered already.</exception>
    public void RegisterWriter(IDriveWriter writer)
    {
        ArgumentNullException.ThrowIfNull(writer);
        ObjectDisposedException.ThrowIf(_disposed, this);
        _watchdog.Start(); // first: no writer is registered that no watchdog watches
        lock (GateLock)
        {
            if (_writers.Contains(writer))
            {
                throw new ArgumentException($"Writer '{writer.Name}' is already registered with pilot '{Name}'.", nameof(writer));
            }

            _writers.Add(writer);
        }

        // A plain DObject is memory only until an output is attached: zeroed on the stopping thread.
        _lanes.Add(writer, inline: writer is DObject { Output: null });
        _watchdog.Wake();
    }

    /// <summary>
    /// Zeroes every registered writer — every time, whatever else happens — and stops the running
    /// DriveTask, whose <c>Wait()</c> then throws <see cref="DriveStoppedException"/>.
    /// </summary>
    /// <exception cref="AggregateException">One or more writers failed to zero; every other writer was still zeroed.</exception>
    public void DriveStop() => DriveStopCore(StopReason.DriveStop, "DriveStop() was called");

    /// <summary>
    /// Runs the watchdog's check now: stops the vehicle (reason <see cref="StopReason.Watchdog"/>)
    /// if rule (a) or (b) holds. The watchdog thread calls this at exactly the moments a rule can
    /// start to hold.
    /// </summary>
    /// <returns>True if it stopped the vehicle.</returns>
    public bool SecurityCheck()
    {
        long now = Clock.Timestamp;
        string? why = null;
        (DriveTask? task, IDriveWriter[] writers, long timeoutNs) = Observe();
        if (task is { State: DriveTaskState.Running })
        {
            long age = now - task.LastCycleTimestamp;
            long conditionAge = now - task.ConditionWatchTimestamp;
            if (age >= timeoutNs)
            {
                why = $"the last completed control cycle of '{task.Name}' was {age / 1e6:0.#} ms ago, DriveTaskTimeout is {timeoutNs / 1e6:0.#} ms";
            }
            else if (conditionAge >= timeoutNs)
            {
                why = $"the stop conditions of '{task.Name}' have not completed a poll for {conditionAge / 1e6:0.#} ms (a condition is blocked in MoveNext()), DriveTaskTimeout is {timeoutNs / 1e6:0.#} ms";
            }
        }
        else
        {
            // No task, or one that is ending (after a normal end its drives are as it left them,
            // and a slow finally must not leave them running unwatched).
            string context = task is null ? "with no DriveTask running" : $"while DriveTask '{task.Name}' is ending";
            foreach (IDriveWriter w in writers)
            {
                long age = now - w.LastWriteTimestamp;
                if (!SafeIsZero(w) && age >= timeoutNs)
                {
                    why = $"drive '{w.Name}' has held a non-zero command for {age / 1e6:0.#} ms {context}, DriveTaskTimeout is {timeoutNs / 1e6:0.#} ms";
                    break;
                }
            }
        }

        if (why is null)
        {
            return false;
        }

        AggregateException? failure = null;
        try
        {
            if (!DriveStopCore(StopReason.Watchdog, why, checkCurrent: true, expected: task))
            {
                return false; // the task checked has gone (another one may have started): plan again
            }
        }
        catch (AggregateException ex)
        {
            failure = ex;
        }

        // Counted and logged after the zeroing, never before it.
        Interlocked.Increment(ref _watchdogStops);
        _watchdog.LastStop = now;
        PilotLog.WatchdogFired(_logger, Name, why);
        if (failure is not null)
        {
            PilotLog.ZeroFailed(_logger, Name, failure);
        }

        return true;
    }

    /// <summary>Stops the vehicle and the watchdog; the pilot can no longer be driven.</summary>
    public void Dispose()
    {
        Dispose(true);
        GC.SuppressFinalize(this);
    }

    /// <summary>Formats the pilot for diagnostics.</summary>
    /// <returns>The name and the running task.</returns>
    public override string ToString() => $"Pilot '{Name}'" + (CurrentTask is { } t ? $" driven by {t.Name}" : string.Empty);

    /// <summary>Stops the vehicle and the watchdog.</summary>
    /// <param name="disposing">True from <see cref="Dispose()"/>.</param>
    protected virtual void Dispose(bool disposing)
    {
        if (_disposed)
        {
            return;
        }

        if (ReferenceEquals(Default, this))
        {
            Default = null;
        }

        lock (GateLock)
        {
            _disposed = true; // from here on no write reaches a drive: the watchdog is going away
        }

        try
        {
            DriveStopCore(StopReason.DriveStop, "the pilot was disposed");
        }
        catch (AggregateException ex)
        {
            PilotLog.ZeroFailed(_logger, Name, ex);
        }

        AppDomain.CurrentDomain.ProcessExit -= OnProcessExit;
        _watchdog.Stop(wait: disposing);

        if (disposing)
        {
            _lanes.Dispose();
        }
    }

    /// <summary>
    /// Called on the writing thread before every write or zeroing of a drive, outside any lock:
    /// a simulator brings its physics up to now with the commands still in force.
    /// </summary>
    protected internal virtual void BeforeCommandChange()
    {
    }

    /// <summary>Whether a write may go through now. Read under the writer's lock.</summary>
    internal bool WritesAllowed() => !_writesBlocked && !_disposed;

    /// <summary>
    /// Refuses a write from a DriveTask that does not drive this pilot: stopping that task would not
    /// stop this drive (it would go on until this pilot's own watchdog noticed).
    /// </summary>
    /// <param name="drive">The drive written, for the message.</param>
    /// <exception cref="InvalidOperationException">The calling thread runs another pilot's DriveTask.</exception>
    internal void ThrowIfForeignTask(string drive)
    {
        DriveTask? task = DriveTask.Current;
        if (task is null || ReferenceEquals(task.Listener, this))
        {
            return;
        }

        string drives = task.Listener is PilotBase other ? $"drives pilot '{other.Name}'" : "drives no pilot";
        throw new InvalidOperationException(
            $"DriveTask '{task.Name}' {drives} but wrote drive '{drive}' of pilot '{Name}': stopping that task would not stop this drive, so the write is refused. Run the movement on pilot '{Name}' (MovementDefinition.Pilot, PilotBase.Bind).");
    }

    /// <summary>A drive got an output: it is sent a keep-alive every control cycle from now on.</summary>
    internal void OutputAttached(DObject drive)
    {
        _lanes.MoveToLane(drive); // its Zero() now runs the output's code: it may hang
        lock (GateLock)
        {
            Volatile.Write(ref _outputDrives, [.. _outputDrives, drive]);
        }
    }

    /// <summary>After a write attempt, outside the lock.</summary>
    internal void AfterWrite(bool accepted)
    {
        if (!accepted)
        {
            Interlocked.Increment(ref _refusedWrites);
            return;
        }

        // With no task the watchdog plans by write times (rule b); a task keeps it planning by cycles.
        if (Volatile.Read(ref _current) is null)
        {
            _watchdog.Wake();
        }
    }

    void IDriveTaskListener.OnStarting(DriveTask task)
    {
        ObjectDisposedException.ThrowIf(_disposed, this);
        _watchdog.Start(); // first: if it cannot start, the pilot has not taken the task
        TimeSpan timeout = Timeout; // read once: the task is watched with the timeout in force now
        if (task.Interval >= timeout)
        {
            throw new InvalidOperationException(
                $"Pilot '{Name}': DriveTask '{task.Name}' would tick every {task.Interval.TotalMilliseconds:0.###} ms, but the watchdog's DriveTaskTimeout is {timeout.TotalMilliseconds:0.###} ms; the interval must be shorter than the timeout, or the watchdog would stop every run.");
        }

        lock (GateLock)
        {
            if (_current is { } running)
            {
                throw new InvalidOperationException(
                    $"Pilot '{Name}' is already driven by DriveTask '{running.Name}' ({running.State}); one DriveTask drives a vehicle at a time. Wait for it to end (or stop it) before starting '{task.Name}'.");
            }

            _current = task;
            _taskTimeoutNs = DriveClock.ToNanoseconds(timeout);
            _zeroedForStop = null;
            _writesBlocked = false;
        }

        _watchdog.Wake();
    }

    void IDriveTaskListener.OnCycle(DriveTask task)
    {
        DObject[] outputs = Volatile.Read(ref _outputDrives);
        if (outputs.Length == 0 || _writesBlocked || !ReferenceEquals(Volatile.Read(ref _current), task))
        {
            return;
        }

        foreach (DObject d in outputs)
        {
            d.KeepAlive();
        }
    }

    void IDriveTaskListener.OnStopping(DriveTask task, StopReason reason)
    {
        if (reason == StopReason.Completed)
        {
            return;
        }

        lock (GateLock)
        {
            if (ReferenceEquals(_current, task))
            {
                _writesBlocked = true;
                if (ReferenceEquals(_zeroedForStop, task))
                {
                    return; // DriveStop or the watchdog zeroed everything for this very stop
                }
            }
        }

        ZeroAll();
    }

    void IDriveTaskListener.OnEnded(DriveTask task)
    {
        lock (GateLock)
        {
            if (ReferenceEquals(_current, task))
            {
                _current = null;
                _zeroedForStop = null;
                _writesBlocked = false;
            }
        }

        _watchdog.Wake();
    }

    /// <summary>
    /// Every stop of the vehicle, in one place: blocks the running task's writes, zeroes every
    /// writer (side by side, within the timeout), then stops the task with the zeroing's failure.
    /// </summary>
    /// <param name="reason">Why.</param>
    /// <param name="detail">What happened, in words.</param>
    /// <param name="checkCurrent">
    /// True to stop only if the task driving the pilot is still <paramref name="expected"/> (null:
    /// still none), and otherwise return false doing nothing (the watchdog, whose check saw one task).
    /// </param>
    /// <param name="expected">The task the caller saw; with <paramref name="checkCurrent"/> only.</param>
    /// <returns>False if <paramref name="checkCurrent"/> found another task; true once stopped.</returns>
    /// <exception cref="AggregateException">Writers that failed to zero (every other one was zeroed); the task is stopped all the same.</exception>
    internal bool DriveStopCore(StopReason reason, string detail, bool checkCurrent = false, DriveTask? expected = null)
    {
        DriveTask? task;
        lock (GateLock)
        {
            task = _current;
            if (checkCurrent && !ReferenceEquals(task, expected))
            {
                return false;
            }

            if (task is not null)
            {
                _writesBlocked = true;
            }
        }

        AggregateException? failure = null;
        try
        {
            ZeroAll();
        }
        catch (AggregateException ex)
        {
            failure = ex;
        }

        if (task is not null)
        {
            lock (GateLock)
            {
                if (ReferenceEquals(_current, task))
                {
                    _zeroedForStop = task;
                }
            }

            task.StopCore(reason, detail, failure);
        }

        if (failure is not null)
        {
            throw failure;
        }

        return true;
    }

    /// <summary>The task driving the pilot, its writers and the timeout it is watched with, read together.</summary>
    internal (DriveTask? Task, IDriveWriter[] Writers, long TimeoutNs) Observe()
    {
        lock (GateLock)
        {
            return (_current, _writers.ToArray(), TimeoutNsUnderGate());
        }
    }

    /// <summary>The timeout the watchdog applies now, ns.</summary>
    /// <summary>The running task's timeout (fixed when it started), or <see cref="Timeout"/> with no task. Under <see cref="GateLock"/>.</summary>
    private long TimeoutNsUnderGate() => _current is null ? DriveClock.ToNanoseconds(Timeout) : _taskTimeoutNs;

    /// <summary>Zeroes every writer, side by side; a failing or hanging writer does not keep the others from being zeroed.</summary>
    /// <exception cref="AggregateException">Writers that failed, after all were tried.</exception>
    private void ZeroAll()
    {
        List<Exception>? failures = _lanes.ZeroAll(WatchedTimeout);
        Interlocked.Increment(ref _zeroings);
        if (failures is not null)
        {
            throw new AggregateException($"Pilot '{Name}': {failures.Count} drive(s) failed to zero; the others were zeroed.", failures);
        }
    }

    internal static bool SafeIsZero(IDriveWriter w)
    {
        try
        {
            return w.IsZero;
        }
        catch (Exception)
        {
            return false;
        }
    }

    private void OnProcessExit(object? sender, EventArgs e)
    {
        try
        {
            DriveStopCore(StopReason.DriveStop, "the process is exiting");
        }
        catch (AggregateException)
        {
            // Nothing more can be done while the process exits.
        }
    }
}
