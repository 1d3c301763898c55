using System.Collections.Concurrent;
using System.Runtime.ExceptionServices;
using Microsoft.Extensions.Logging;
using Microsoft.Extensions.Logging.Abstractions;

namespace ClumsyCore;

/// <summary>
/// Runs a movement — an <see cref="IEnumerable{T}"/> of <see cref="bool"/> that yields once per
/// control cycle — as a fixed-rate control loop on its own thread: <c>MoveNext()</c> is called at
/// <c>t0, t0+P, t0+2P, …</c> (<c>P</c> = <see cref="Configuration.DriveTaskInterval"/>), with
/// optional <see cref="DoUntil(IEnumerable{bool})"/> stop conditions polled every tick.
/// </summary>
/// <remarks>
/// <para><b>How it ends.</b> The movement returning false ends it normally
/// (<see cref="stopped_reason"/> 0, drives as the movement left them). A condition yielding true
/// ends it with that condition's id; an exception in the movement or a condition with -1 and
/// <see cref="Wait()"/> rethrows it; <see cref="stopToken"/>, the pilot's <c>DriveStop()</c> or its
/// watchdog end it with -1 and <see cref="Wait()"/> throws <see cref="DriveStoppedException"/>.
/// In all but the normal end the pilot zeroes every drive before anything else happens, and no
/// later write of the task reaches a drive. Every iterator is disposed exactly once, on the thread
/// that ran it, after its current <c>MoveNext()</c> returns; <see cref="Wait()"/> returns only
/// after that.</para>
/// <para><b>Threads.</b> The movement runs on a dedicated loop thread; conditions run on a second
/// dedicated thread, so a slow condition cannot delay the movement's ticks and conditions keep
/// being polled while the movement is blocked. With <see cref="DriveTaskOptions.Scheduler"/> both run
/// on one shared worker instead, with the same semantics (docs/ARCHITECTURE.md, "The executor contract"). Every public member may be called from any thread;
/// <see cref="Wait()"/> from the task's own threads throws rather than deadlocking.
/// <see cref="Statistics"/> can be read at any time, during and after the run.</para>
/// <para><b>Clock.</b> The task runs on its pilot's clock (or <see cref="DriveTaskOptions.Clock"/>,
/// by default <see cref="DriveClock.RealTime"/>). On a <see cref="VirtualClock"/> it runs as fast
/// as the CPU allows and deterministically when driven from participating threads.</para>
/// </remarks>
public sealed partial class DriveTask
{
    /// <summary>The last task id handed out.</summary>
    private static long s_lastId;

    /// <summary>Enumerators being run now, to refuse running one enumerator in two tasks at once.</summary>
    private static readonly ConcurrentDictionary<object, DriveTask> s_running = new(ReferenceEqualityComparer.Instance);

    /// <summary>The logger factory's logger, cached.</summary>
    private static ILogger s_logger = NullLogger.Instance;

    /// <summary>Where DriveTasks log by default.</summary>
    private static ILoggerFactory s_loggerFactory = NullLoggerFactory.Instance;

    /// <summary>Guards the state below; never held while user code or a listener runs.</summary>
    private readonly Lock _lock = new();

    /// <summary>The pilot to tell about starting, stopping and ending, if any.</summary>
    private readonly IDriveTaskListener? _listener;

    /// <summary>Where to log.</summary>
    private readonly ILogger _logger;

    /// <summary>The tags of this task's measurements (pilot, task name), made once so no tick allocates them.</summary>
    private readonly KeyValuePair<string, object?>[] _tags;

    /// <summary>The priority the loop thread asks for.</summary>
    private readonly DriveThreadPriority _priorityAsked;

    /// <summary>The shared scheduler to run on, or null for dedicated threads.</summary>
    private readonly DriveTaskScheduler? _scheduler;

    /// <summary>Set when the task has ended.</summary>
    private readonly ClockSignal _completed;

    /// <summary>How long the dedicated loop spins before each deadline; null on a virtual clock and a shared scheduler (no spin).</summary>
    private readonly LoopSpin? _spin;

    /// <summary>Completes when the task has ended, for <see cref="WaitAsync"/>.</summary>
    private readonly TaskCompletionSource<int> _completion = new(TaskCreationOptions.RunContinuationsAsynchronously);

    /// <summary>The cancellable waits of <see cref="WaitAsync"/> still pending. Under <see cref="_lock"/>.</summary>
    private List<CancellableWait>? _asyncWaiters;

    /// <summary>Whether <see cref="_completion"/> has been completed and the waiters with it. Under <see cref="_lock"/>.</summary>
    private bool _asyncWaitersClosed;

    /// <summary>The stop conditions, in registration order. Under <see cref="_lock"/>.</summary>
    private readonly List<ConditionEntry> _conditions = [];

    /// <summary>The drives that could not be zeroed when the task stopped, if any. Under <see cref="_lock"/>.</summary>
    private AggregateException? _zeroingFailure;

    /// <summary>
    /// When the stop conditions last completed a poll round (or the first was added); long.MaxValue
    /// while there is no live condition. The watchdog's rule (a) watches it beside the movement's cycle.
    /// </summary>
    private long _conditionWatch = long.MaxValue;

    /// <summary>Exceptions that came after the one that decided the outcome. Under <see cref="_lock"/>.</summary>
    private readonly List<Exception> _suppressed = [];

    /// <summary>The movement's work, from the start on.</summary>
    private MovementWork? _movementWork;

    /// <summary>Why the task ended. Under <see cref="_lock"/>.</summary>
    private StopReason _reason;

    /// <summary>The seed's integer outcome. Under <see cref="_lock"/>.</summary>
    private int _stoppedReason;

    /// <summary>The exception that decided the outcome, if any. Under <see cref="_lock"/>.</summary>
    private ExceptionDispatchInfo? _error;

    /// <summary>When the stop was decided, or -1. Under <see cref="_lock"/>.</summary>
    private long _stopTimestamp = -1;

    /// <summary>What stopped the task, in words. Under <see cref="_lock"/>.</summary>
    private string _detail = string.Empty;

    /// <summary>Works not wound up yet (movement, conditions), and stoppers still telling the pilot. Under <see cref="_lock"/>.</summary>
    private int _pendingWorkers;

    /// <summary>The id the next automatically numbered condition gets. Under <see cref="_lock"/>.</summary>
    private int _nextConditionId = 1;

    /// <summary>Timestamp of the last overrun log message.</summary>
    private long _lastOverrunLog = long.MinValue;

    /// <summary>Overruns not logged since the last message.</summary>
    private long _overrunsNotLogged;

    /// <summary>Overruns in total, for log messages.</summary>
    private long _overrunCount;

    private DriveTask(DriveTaskOptions options, IDriveTaskListener? listener)
    {
        Id = Interlocked.Increment(ref s_lastId);
        Name = options.Name ?? $"DriveTask#{Id}";
        _listener = listener;
        if (options.Clock is not null && listener is not null && !ReferenceEquals(options.Clock, listener.Clock))
        {
            throw new ArgumentException(
                $"DriveTask '{Name}': the options name a clock other than the clock of the vehicle the movement drives; a task runs on its vehicle's clock.",
                nameof(options));
        }

        _hot.Clock = options.Clock ?? listener?.Clock ?? options.Scheduler?.Clock ?? DriveClock.RealTime;
        if (options.Scheduler is { } scheduler && !ReferenceEquals(scheduler.Clock, _hot.Clock))
        {
            throw new ArgumentException(
                $"DriveTask '{Name}': the scheduler '{scheduler.Name}' runs on another clock than the task's; give it the vehicle's clock.",
                nameof(options));
        }

        _scheduler = options.Scheduler;
        _tags = DriveTaskTelemetry.TagsFor(listener?.Name, options.Name);
        TimeSpan interval = options.Interval ?? TimeSpan.FromMilliseconds(Configuration.conf.DriveTaskInterval);
        if (interval < TimeSpan.FromMicroseconds(50) || interval > TimeSpan.FromSeconds(1))
        {
            throw new ArgumentOutOfRangeException(nameof(options), interval, $"DriveTask '{Name}': the interval must be between 50 µs and 1 s.");
        }

        if (_scheduler is not null && interval <= _scheduler.Tolerance)
        {
            throw new ArgumentException(
                $"DriveTask '{Name}': its interval ({interval.TotalMilliseconds} ms) is not longer than the tolerance ({_scheduler.Tolerance.TotalMilliseconds} ms) of the scheduler '{_scheduler.Name}', so every tick would overrun. Use a longer interval or a scheduler with a smaller tolerance.",
                nameof(options));
        }

        _hot.PeriodNs = DriveClock.ToNanoseconds(interval);
        if (options.Spin is { } spin && (spin < TimeSpan.Zero || spin > interval / 2))
        {
            throw new ArgumentOutOfRangeException(nameof(options), spin, $"DriveTask '{Name}': the spin must be between 0 and half the interval ({(interval / 2).TotalMilliseconds} ms).");
        }

        if (!_hot.Clock.IsVirtual && _scheduler is null)
        {
            TimeSpan? chosen = options.Spin ?? (_hot.Clock.Spin > TimeSpan.Zero ? _hot.Clock.Spin : null);
            _spin = chosen is { } c ? LoopSpin.Fixed(c, interval) : LoopSpin.Default(interval);
        }

        _logger = options.Logger is null ? s_logger : GuardedLogger.Guard(options.Logger);
        _priorityAsked = options.Priority;
        _completed = _hot.Clock.CreateSignal();
        _hot.Stats = new TickRecorder(_hot.PeriodNs, preallocate: !_hot.Clock.IsVirtual);
    }

    /// <summary>Where DriveTasks log when <see cref="DriveTaskOptions.Logger"/> is not given. Default: nothing.</summary>
    /// <exception cref="ArgumentNullException">Set to null.</exception>
    public static ILoggerFactory LoggerFactory
    {
        get => s_loggerFactory;
        set
        {
            ArgumentNullException.ThrowIfNull(value);
            s_loggerFactory = value;
            s_logger = GuardedLogger.Guard(value.CreateLogger("ClumsyCore.DriveTask"));
        }
    }

    /// <summary>The DriveTask whose movement or conditions run on the calling thread, or null.</summary>
    public static DriveTask? Current => WorkExecutor.RunningOnThisThread;

    /// <summary>Told about every DriveTask started on this thread (the queue uses it to stop the running task).</summary>
    [ThreadStatic]
    internal static Action<DriveTask>? t_startObserver;

    /// <summary>Told about DriveTasks started within an asynchronous queue action's flow, on any thread.</summary>
    private static readonly AsyncLocal<Action<DriveTask>?> s_flowStartObserver = new();

    /// <summary>
    /// The observer that flows with the calling asynchronous code (an asynchronous queue action and its
    /// continuations): told about every DriveTask started in that flow, except from a DriveTask's own
    /// threads. <see cref="t_startObserver"/> of the starting thread comes first.
    /// </summary>
    internal static Action<DriveTask>? FlowStartObserver
    {
        get => s_flowStartObserver.Value;
        set => s_flowStartObserver.Value = value;
    }

    /// <summary>The pilot an unbound movement drives (set by the pilot layer's default pilot).</summary>
    internal static IDriveTaskListener? DefaultListener { get; set; }

    /// <summary>The scheduler this task runs on, or null when it has its own threads.</summary>
    public DriveTaskScheduler? Scheduler => _scheduler;

    /// <summary>A number unique in this process.</summary>
    public long Id { get; }

    /// <summary>The name used in logs, statistics and errors.</summary>
    public string Name { get; }

    /// <summary>The clock this task runs on.</summary>
    public DriveClock Clock => _hot.Clock;

    /// <summary>The tick period this task runs with (fixed when it starts).</summary>
    public TimeSpan Interval => DriveClock.ToTimeSpan(_hot.PeriodNs);

    /// <summary>
    /// How long before each deadline the task's loop stops sleeping and spins (zero on a virtual
    /// clock and on a shared scheduler); see <see cref="DriveTaskOptions.Spin"/>.
    /// </summary>
    public TimeSpan Spin => DriveClock.ToTimeSpan(_spin?.Ns ?? 0);

    /// <summary>The loop's spin, or null (virtual clock, shared scheduler): for the spin budget's tests.</summary>
    internal LoopSpin? SpinControl => _spin;

    /// <summary>Where the task is in its life.</summary>
    public DriveTaskState State => (DriveTaskState)_hot.State;

    /// <summary>Whether the task has ended: iterators disposed, <see cref="Wait()"/> returns at once.</summary>
    public bool IsCompleted => _hot.State == (int)DriveTaskState.Ended;

    /// <summary>Why the task ended, or <see cref="StopReason.None"/> while it runs.</summary>
    public StopReason StopReason
    {
        get
        {
            lock (_lock)
            {
                return _reason;
            }
        }
    }

    /// <summary>
    /// The seed's outcome code: 0 for a normal end, the firing condition's id, or -1 for an
    /// exception or an outside stop. 0 while the task still runs.
    /// </summary>
    public int stopped_reason
    {
        get
        {
            lock (_lock)
            {
                return _stoppedReason;
            }
        }
    }

    /// <summary>
    /// True once the task is stopping or has ended. Setting it to true stops the task at once: the
    /// drives are zeroed, the loop does not tick again, and <see cref="Wait()"/> throws
    /// <see cref="DriveStoppedException"/>. Setting false does nothing (a stop cannot be undone).
    /// </summary>
    public bool stopToken
    {
        get => _hot.State != (int)DriveTaskState.Running;
        set
        {
            if (value)
            {
                Stop();
            }
        }
    }

    /// <summary>The exception the movement or a condition threw, once the task faulted.</summary>
    public Exception? Exception
    {
        get
        {
            lock (_lock)
            {
                return _error?.SourceException;
            }
        }
    }

    /// <summary>
    /// The drives that could not be zeroed when the task stopped (a writer that threw or hung), or
    /// null. The stop keeps its reason: <see cref="Wait()"/> throws <see cref="DriveStoppedException"/>
    /// carrying this (or, for a fault, the movement's exception, with this in <see cref="SuppressedExceptions"/>).
    /// </summary>
    public AggregateException? ZeroingFailure
    {
        get
        {
            lock (_lock)
            {
                return _zeroingFailure;
            }
        }
    }

    /// <summary>Exceptions that came after the one that decided the outcome (logged, kept here).</summary>
    public IReadOnlyList<Exception> SuppressedExceptions
    {
        get
        {
            lock (_lock)
            {
                return _suppressed.ToArray();
            }
        }
    }

    /// <summary>A snapshot of the tick statistics; cheap, safe during the run (then it may be one tick behind in some of its parts).</summary>
    public DriveTaskStatistics Statistics => _hot.Stats.Snapshot(Volatile.Read(ref _hot.ZeroTicks));

    /// <summary>
    /// When the stop conditions last completed a poll, on <see cref="Clock"/>; <see cref="long.MaxValue"/>
    /// while no condition is live (none added, or all ended). For the watchdog's rule (a).
    /// </summary>
    internal long ConditionWatchTimestamp => Volatile.Read(ref _conditionWatch);

    /// <summary>The pilot this task drives, or null.</summary>
    internal IDriveTaskListener? Listener => _listener;

    /// <summary>When the last control cycle completed, on <see cref="Clock"/>; the start time before the first.</summary>
    public long LastCycleTimestamp => Volatile.Read(ref _hot.LastCycle);

    /// <summary>The timestamp of the first deadline.</summary>
    public long StartTimestamp => _hot.T0;

    /// <summary>When the stop (of any kind, a normal end included) was decided, on <see cref="Clock"/>; -1 while running.</summary>
    public long StopTimestamp
    {
        get
        {
            lock (_lock)
            {
                return _stopTimestamp;
            }
        }
    }

    /// <summary>What ended the task, in words (for the watchdog: how old the last cycle was); empty while running.</summary>
    public string StopDetail
    {
        get
        {
            lock (_lock)
            {
                return _detail;
            }
        }
    }

    /// <summary>The lateness histogram's non-empty buckets (lower ns, upper ns, count), for plots.</summary>
    /// <returns>A copy of the buckets.</returns>
    public IReadOnlyList<(long LowerNs, long UpperNs, int Count)> GetLatenessHistogram() => _hot.Stats.LatenessBuckets(Volatile.Read(ref _hot.ZeroTicks));

    /// <summary>
    /// Runs <paramref name="movement"/> to its end on a new thread and blocks until it has ended.
    /// </summary>
    /// <param name="movement">The movement: one <c>yield return</c> per control cycle.</param>
    /// <returns><see cref="stopped_reason"/>: 0 for a normal end.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="movement"/> is null.</exception>
    /// <exception cref="DriveStoppedException">The task was stopped from outside (stopToken, DriveStop, watchdog).</exception>
    /// <exception cref="Exception">Whatever the movement threw, with its original stack trace.</exception>
    public static int WaitDriveTask(IEnumerable<bool> movement) => WaitDriveTaskBegin(movement, DriveTaskOptions.Default).Wait();

    /// <summary>Runs <paramref name="movement"/> with <paramref name="options"/> and blocks until it has ended.</summary>
    /// <param name="movement">The movement.</param>
    /// <param name="options">Clock, interval, name, logger, priority.</param>
    /// <returns><see cref="stopped_reason"/>.</returns>
    public static int WaitDriveTask(IEnumerable<bool> movement, DriveTaskOptions options) => WaitDriveTaskBegin(movement, options).Wait();

    /// <summary>
    /// Runs <paramref name="movement"/> and blocks until it has ended; cancelling
    /// <paramref name="cancellationToken"/> stops the task like <see cref="stopToken"/> (drives zeroed,
    /// <see cref="DriveStoppedException"/> thrown).
    /// </summary>
    /// <param name="movement">The movement.</param>
    /// <param name="cancellationToken">Stops the task when cancelled.</param>
    /// <returns><see cref="stopped_reason"/>.</returns>
    public static int WaitDriveTask(IEnumerable<bool> movement, CancellationToken cancellationToken) =>
        WaitDriveTask(movement, DriveTaskOptions.Default, cancellationToken);

    /// <summary>Runs <paramref name="movement"/> with <paramref name="options"/>, stopping it if <paramref name="cancellationToken"/> is cancelled.</summary>
    /// <param name="movement">The movement.</param>
    /// <param name="options">The options.</param>
    /// <param name="cancellationToken">Stops the task when cancelled.</param>
    /// <returns><see cref="stopped_reason"/>.</returns>
    public static int WaitDriveTask(IEnumerable<bool> movement, DriveTaskOptions options, CancellationToken cancellationToken)
    {
        ArgumentNullException.ThrowIfNull(movement);
        cancellationToken.ThrowIfCancellationRequested();
        DriveTask task = WaitDriveTaskBegin(movement, options);
        using (cancellationToken.Register(static s => ((DriveTask)s!).StopCore(StopReason.StopRequested, "cancellation was requested"), task))
        {
            return task.Wait();
        }
    }

    /// <summary>Starts <paramref name="movement"/> on a new thread and returns at once.</summary>
    /// <param name="movement">The movement: one <c>yield return</c> per control cycle.</param>
    /// <returns>The running task; add conditions with <see cref="DoUntil(IEnumerable{bool})"/>, then <see cref="Wait()"/>.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="movement"/> is null.</exception>
    /// <exception cref="InvalidOperationException">The vehicle is already driven by another task, or this enumerator is already running.</exception>
    public static DriveTask WaitDriveTaskBegin(IEnumerable<bool> movement) => WaitDriveTaskBegin(movement, DriveTaskOptions.Default);

    /// <summary>Starts <paramref name="movement"/> with <paramref name="options"/> and returns at once.</summary>
    /// <param name="movement">The movement.</param>
    /// <param name="options">Clock, interval, name, logger, priority.</param>
    /// <returns>The running task.</returns>
    public static DriveTask WaitDriveTaskBegin(IEnumerable<bool> movement, DriveTaskOptions options)
    {
        ArgumentNullException.ThrowIfNull(movement);
        ArgumentNullException.ThrowIfNull(options);
        IDriveTaskListener? listener = options.Listener ?? (movement as IDriveTaskBinding)?.Listener ?? DefaultListener;
        var task = new DriveTask(options, listener);
        task.Start(movement);
        (t_startObserver ?? (Current is null ? s_flowStartObserver.Value : null))?.Invoke(task);
        return task;
    }

    /// <summary>Stops the task now, like setting <see cref="stopToken"/>.</summary>
    /// <returns>True if this call stopped it; false if it was already stopping or ended.</returns>
    public bool Stop() => StopCore(StopReason.StopRequested, "stopToken was set");

    /// <summary>
    /// Blocks until the task has ended — every iterator disposed and, unless it ended normally, the
    /// drives zeroed — and returns <see cref="stopped_reason"/>. May be called any number of times,
    /// from any thread but the task's own.
    /// </summary>
    /// <returns>0 for a normal end, or the id of the condition that fired.</returns>
    /// <exception cref="DriveStoppedException">The task was stopped from outside.</exception>
    /// <exception cref="InvalidOperationException">Called from the task's own movement or condition.</exception>
    /// <exception cref="Exception">The exception the movement or a condition threw, with its original stack trace.</exception>
    public int Wait()
    {
        ThrowIfOwnThread(nameof(Wait));
        ThrowIfSharedWorkerThread(nameof(Wait));
        _hot.Clock.Wait(_completed);
        _movementWork?.Host.Join(); // no thread of the task's is left behind
        Volatile.Read(ref _conditionWork)?.Host.Join();
        return Outcome();
    }

    /// <summary>
    /// Waits without blocking for the task to end. Cancelling <paramref name="cancellationToken"/>
    /// abandons the wait only; it does not stop the vehicle (use <see cref="Stop"/> for that).
    /// </summary>
    /// <param name="cancellationToken">Abandons the wait.</param>
    /// <returns><see cref="stopped_reason"/>, or the exception <see cref="Wait()"/> would throw.</returns>
    /// <remarks>
    /// The task is completed by the thread that ended the DriveTask, with or without a token (no hop
    /// through the thread pool in between), and its continuations run asynchronously: on a
    /// <see cref="VirtualClock"/> an awaiting queue action goes on at the virtual instant the task ended.
    /// </remarks>
    public Task<int> WaitAsync(CancellationToken cancellationToken = default)
    {
        Task<int> completion = _completion.Task;
        if (!cancellationToken.CanBeCanceled || completion.IsCompleted)
        {
            return completion;
        }

        if (cancellationToken.IsCancellationRequested)
        {
            return Task.FromCanceled<int>(cancellationToken);
        }

        var waiter = new CancellableWait(this);
        lock (_lock)
        {
            if (_asyncWaitersClosed)
            {
                return completion;
            }

            (_asyncWaiters ??= []).Add(waiter);
        }

        waiter.Register(cancellationToken);
        return waiter.Task;
    }

    /// <summary>Stops the task for <paramref name="reason"/>; used by the pilot (DriveStop, watchdog).</summary>
    /// <param name="reason">Why.</param>
    /// <param name="detail">What happened, in words.</param>
    /// <param name="zeroingFailure">The drives the stopper could not zero, if any: kept with the reason.</param>
    internal bool StopCore(StopReason reason, string detail, AggregateException? zeroingFailure = null) => TryStop(reason, -1, null, detail, zeroingFailure);

    /// <summary>Formats the task for diagnostics.</summary>
    /// <returns>Name and state.</returns>
    public override string ToString() => $"{Name} ({State})";

    private void Start(IEnumerable<bool> movement)
    {
        IEnumerator<bool> enumerator = movement.GetEnumerator()
            ?? throw new InvalidOperationException($"DriveTask '{Name}': the movement's GetEnumerator() returned null.");
        if (!s_running.TryAdd(enumerator, this))
        {
            string other = s_running.TryGetValue(enumerator, out DriveTask? t) ? t.Name : "another task";
            throw new InvalidOperationException(
                $"DriveTask '{Name}': this movement's enumerator is already being run by '{other}'. Hand each DriveTask its own sequence (call the movement's method again).");
        }

        _hot.Movement = enumerator;
        _hot.T0 = _hot.Clock.Timestamp;
        _hot.LastCycle = _hot.T0;
        _pendingWorkers = 1;
        MovementWork work;
        try
        {
            work = new MovementWork(this, NewExecutor(Name));
            _movementWork = work; // before the pilot knows the task: a stop from then on wakes the work
            _listener?.OnStarting(this);
        }
        catch
        {
            s_running.TryRemove(enumerator, out _);
            _hot.State = (int)DriveTaskState.Ended;
            enumerator.Dispose();
            throw;
        }

        DriveTaskTelemetry.TaskStarted(_tags);
        try
        {
            _spin?.Take();
            work.Host.Add(work);
        }
        catch
        {
            // Nothing ran: give the vehicle back and leave no executor or registration behind.
            _spin?.Return();
            work.Host.TaskEnded(this);
            s_running.TryRemove(enumerator, out _);
            _hot.State = (int)DriveTaskState.Ended;
            DriveTaskTelemetry.TaskEnded(StopReason.Faulted, _tags);
            try
            {
                _listener?.OnEnded(this);
            }
            finally
            {
                enumerator.Dispose();
            }

            throw;
        }
    }

    /// <summary>
    /// The executor for one more work of this task — the one place that knows whether the task is
    /// shared: its scheduler's worker (the same for the movement and the conditions), or a thread of
    /// its own for each work.
    /// </summary>
    private WorkExecutor NewExecutor(string name) =>
        _scheduler is null ? new DedicatedExecutor(_hot.Clock, name, _priorityAsked) : _movementWork?.Host ?? _scheduler.Assign();

    /// <summary>Throws when waiting would block the shared worker this task needs.</summary>
    private void ThrowIfSharedWorkerThread(string what)
    {
        if (_movementWork?.Host is { IsShared: true } worker && worker.IsCurrentThread)
        {
            throw new InvalidOperationException(
                $"DriveTask '{Name}': {what}() was called on the shared scheduler worker that runs it, which would wait for itself forever.");
        }
    }

    private void ThrowIfOwnThread(string what)
    {
        if (ReferenceEquals(Current, this))
        {
            throw new InvalidOperationException(
                $"DriveTask '{Name}': {what}() was called from the task's own movement or condition, which would wait for itself forever.");
        }
    }

    /// <summary>Decides the outcome (first caller wins), tells the pilot, wakes the threads.</summary>
    private bool TryStop(StopReason reason, int stoppedReason, Exception? error, string detail, AggregateException? zeroingFailure = null)
    {
        bool late;
        lock (_lock)
        {
            late = _hot.State != (int)DriveTaskState.Running;
            if (late)
            {
                if (error is not null)
                {
                    _suppressed.Add(error);
                }
            }
            else
            {
                _hot.State = (int)DriveTaskState.Stopping;
                _stopTimestamp = _hot.Clock.Timestamp;
                _reason = reason;
                _stoppedReason = stoppedReason;
                _error = error is null ? null : ExceptionDispatchInfo.Capture(error);
                _detail = detail;
                _zeroingFailure = zeroingFailure;

                // The stopper counts as a worker until the pilot has been told (drives zeroed): the
                // loop may see Stopping and wind up at once, but the task cannot end before that.
                _pendingWorkers++;
            }
        }

        if (late)
        {
            // An exception after the outcome was decided: kept in SuppressedExceptions and logged, never swallowed.
            if (error is not null)
            {
                DriveTaskTelemetry.Failure(_logger, Name, detail + " after the task had started stopping", error);
            }

            return false;
        }

        try
        {
            // Zero first: nothing, not even a log call, stands between a stop and the zeroing.
            NotifyStopping(reason);
            WakeWorks();
            if (error is not null)
            {
                DriveTaskTelemetry.Failure(_logger, Name, detail, error);
            }
        }
        finally
        {
            WorkerDone();
        }

        return true;
    }

    /// <summary>
    /// Tells the pilot, which zeroes the drives. A failure to zero keeps the stop's reason: it is
    /// recorded as the task's <see cref="ZeroingFailure"/> (and among the suppressed exceptions), so
    /// <see cref="Wait()"/> reports both why the task stopped and which drives did not zero.
    /// </summary>
    private void NotifyStopping(StopReason reason)
    {
        if (_listener is null)
        {
            return;
        }

        try
        {
            _listener.OnStopping(this, reason);
        }
        catch (Exception ex)
        {
            AggregateException failure = ex as AggregateException ?? new AggregateException($"DriveTask '{Name}': the vehicle failed while the task was stopping.", ex);
            lock (_lock)
            {
                _zeroingFailure ??= failure;
                _suppressed.Add(failure);
            }

            DriveTaskTelemetry.Failure(_logger, Name, "the vehicle failed to zero its drives while the task was stopping", failure);
        }
    }

    /// <summary>
    /// An exception after the outcome was decided (disposing an iterator, zeroing a drive): it
    /// becomes the task's fault unless it already faulted; after a normal end the drives are zeroed.
    /// </summary>
    private void Escalate(Exception ex, string what)
    {
        bool zeroNow;
        lock (_lock)
        {
            if (_reason is StopReason.Faulted or StopReason.StopRequested or StopReason.DriveStop or StopReason.Watchdog)
            {
                // A fault, or a stop from outside (a safety stop among them), keeps its reason: the
                // exception becomes the DriveStoppedException's inner one, never the outcome.
                _suppressed.Add(ex);
                zeroNow = false;
            }
            else
            {
                zeroNow = _reason is StopReason.Completed or StopReason.None;
                _reason = StopReason.Faulted;
                _stoppedReason = -1;
                _error = ExceptionDispatchInfo.Capture(ex);
                _detail = what;
            }
        }

        Exception? zeroFailure = null;
        if (zeroNow && _listener is not null)
        {
            try
            {
                _listener.OnStopping(this, StopReason.Faulted); // zero first, log after
            }
            catch (Exception again)
            {
                zeroFailure = again;
                lock (_lock)
                {
                    _suppressed.Add(again);
                }
            }
        }

        DriveTaskTelemetry.Failure(_logger, Name, what, ex);
        if (zeroFailure is not null)
        {
            DriveTaskTelemetry.Failure(_logger, Name, "the vehicle failed to zero its drives after " + what, zeroFailure);
        }
    }

    /// <summary>After a stop was decided: have the executors wind the works up now.</summary>
    private void WakeWorks()
    {
        if (_movementWork is { } movement)
        {
            movement.Host.Wake(movement);
        }

        if (Volatile.Read(ref _conditionWork) is { } conditions)
        {
            conditions.Host.Wake(conditions);
        }
    }

    /// <summary>One work has wound up (or a stopper has told the pilot); the last one ends the task.</summary>
    private void WorkerDone()
    {
        lock (_lock)
        {
            if (--_pendingWorkers > 0)
            {
                return;
            }
        }

        Finish();
    }

    private void Finish()
    {
        _spin?.Return();
        _movementWork?.Host.TaskEnded(this);
        if (_hot.Movement is not null)
        {
            s_running.TryRemove(_hot.Movement, out _);
        }

        if (_listener is not null)
        {
            try
            {
                _listener.OnEnded(this);
            }
            catch (Exception ex)
            {
                Escalate(ex, "the vehicle failed while the task was ending");
            }
        }

        StopReason reason;
        int code;
        string detail;
        lock (_lock)
        {
            _hot.State = (int)DriveTaskState.Ended;
            reason = _reason;
            code = _stoppedReason;
            detail = _detail;
        }

        DriveTaskTelemetry.TaskEnded(reason, _tags);
        long ticks = _hot.Stats.Ticks + Volatile.Read(ref _hot.ZeroTicks); // not a whole snapshot (its percentiles walk both histograms), for one number
        DriveTaskTelemetry.Ended(_logger, Name, reason, code, ticks, detail);
        _completed.Set();
        try
        {
            _completion.TrySetResult(Outcome());
        }
        catch (Exception ex)
        {
            _completion.TrySetException(ex);
        }

        List<CancellableWait>? waiters;
        lock (_lock)
        {
            _asyncWaitersClosed = true;
            waiters = _asyncWaiters;
            _asyncWaiters = null;
        }

        if (waiters is not null)
        {
            foreach (CancellableWait w in waiters)
            {
                w.CompleteLike(_completion.Task);
            }
        }
    }

    /// <summary>
    /// A work of this task (the movement's or the conditions'): how it winds up — its iterators
    /// disposed on the executor's thread, the task told — written once for both.
    /// </summary>
    private abstract class TaskWork(DriveTask task, WorkExecutor host, long sortKey) : DriveWork(task, host, sortKey)
    {
        /// <summary>Whether the work has wound up.</summary>
        private bool _woundUp;

        /// <summary>What the stop says when the engine fails around this work.</summary>
        protected abstract string EngineFailure { get; }

        /// <inheritdoc/>
        public sealed override void Abort(Exception error)
        {
            Task.TryStop(StopReason.Faulted, -1, error, EngineFailure);
            WindUp();
        }

        /// <summary>Disposes the work's iterators, each exactly once.</summary>
        protected abstract void DisposeIterators();

        /// <summary>Disposes the iterators and tells the task, once; returns <see cref="DriveWork.Finished"/>.</summary>
        /// <returns><see cref="DriveWork.Finished"/>.</returns>
        protected long WindUp()
        {
            if (_woundUp)
            {
                return Finished;
            }

            _woundUp = true;
            DriveTask t = Task;

            // On the executor's thread, as always but when its executor could not start (Abort on the caller's).
            bool own = Host.IsCurrentThread;
            if (own)
            {
                Host.Running = t;
            }

            try
            {
                DisposeIterators();
            }
            finally
            {
                if (own)
                {
                    Host.Running = null;
                }

                t.WorkerDone();
            }

            return Finished;
        }
    }

    /// <summary>One <see cref="WaitAsync"/> with a token: completed like the task's completion, or cancelled.</summary>
    private sealed class CancellableWait(DriveTask owner)
    {
        /// <summary>The waiter's task.</summary>
        private readonly TaskCompletionSource<int> _source = new(TaskCreationOptions.RunContinuationsAsynchronously);

        /// <summary>The token's registration, disposed when the wait ends either way.</summary>
        private CancellationTokenRegistration _registration;

        public Task<int> Task => _source.Task;

        /// <summary>Cancels the wait when <paramref name="token"/> is; outside the owner's lock.</summary>
        public void Register(CancellationToken token)
        {
            _registration = token.UnsafeRegister(static (s, t) => ((CancellableWait)s!).Cancel(t), this);
            if (_source.Task.IsCompleted)
            {
                _registration.Dispose(); // completed before the registration was stored
            }
        }

        /// <summary>Ends the wait as <paramref name="completion"/> ended.</summary>
        public void CompleteLike(Task<int> completion)
        {
            bool done = completion.IsFaulted
                ? _source.TrySetException(completion.Exception!.InnerExceptions)
                : _source.TrySetResult(completion.Result);
            if (done)
            {
                _registration.Dispose();
            }
        }

        private void Cancel(CancellationToken token)
        {
            lock (owner._lock)
            {
                owner._asyncWaiters?.Remove(this);
            }

            _source.TrySetCanceled(token);
        }
    }

    /// <summary>The result of an ended task, or its exception.</summary>
    private int Outcome()
    {
        StopReason reason;
        int code;
        ExceptionDispatchInfo? error;
        string detail;
        Exception? inner;
        AggregateException? zeroing;
        lock (_lock)
        {
            reason = _reason;
            code = _stoppedReason;
            error = _error;
            detail = _detail;
            zeroing = _zeroingFailure;
            inner = _suppressed.Find(e => !ReferenceEquals(e, zeroing));
        }

        switch (reason)
        {
            case StopReason.Completed:
                return code;
            case StopReason.ConditionFired when zeroing is null:
                return code;
            case StopReason.Faulted:
                error!.Throw();
                return -1;
            default:
                // An outside stop, or a condition whose stop could not zero every drive: never silent.
                throw new DriveStoppedException(Name, reason, detail, inner, zeroing);
        }
    }
}
