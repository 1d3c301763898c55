namespace ClumsyCore;

/// <summary>
/// A shared scheduler: a few worker threads that run the ticks of many DriveTasks, for fleets and
/// large simulations where a thread per DriveTask costs too much. Pass it as
/// <see cref="DriveTaskOptions.Scheduler"/>; without it each DriveTask has its own thread (the seed's model).
/// </summary>
/// <remarks>
/// <para>Semantics are the same as on a dedicated thread — ticks at <c>t0 + k·P</c>, conditions polled
/// on the same slots after the movement, the end-of-task table, disposal on the thread that ran the
/// iterator — with one difference: a movement or condition that blocks inside <c>MoveNext()</c> holds
/// up every other task on its worker (they overrun, and their watchdogs see it). Use it for
/// movements that never block.</para>
/// <para>Each task is given to one worker (round-robin) for its whole life. On a
/// <see cref="VirtualClock"/> the workers take part in the clock, and a single worker runs thousands
/// of tasks per instant without a thread switch: that is what makes large virtual fleets fast.</para>
/// <para>All members are thread-safe. <see cref="Dispose"/> stops every task still running on it
/// (as <c>stopToken</c> would), waits for them to end and ends the workers.</para>
/// </remarks>
public sealed class DriveTaskScheduler : IDisposable
{
    /// <summary>The workers.</summary>
    private readonly SchedulerWorker[] _workers;

    /// <summary>The next worker to give a task to.</summary>
    private int _nextWorker;

    /// <summary>Whether the scheduler has been disposed.</summary>
    private volatile bool _disposed;

    /// <summary>The longest tolerance <see cref="Create"/> accepts.</summary>
    private static readonly TimeSpan s_maxTolerance = TimeSpan.FromMilliseconds(100);

    private DriveTaskScheduler(DriveClock clock, int workers, string name, DriveThreadPriority priority, TimeSpan tolerance)
    {
        Clock = clock;
        Name = name;
        Tolerance = tolerance;
        long toleranceNs = DriveClock.ToNanoseconds(tolerance);
        _workers = new SchedulerWorker[workers];
        for (int i = 0; i < workers; i++)
        {
            _workers[i] = new SchedulerWorker(this, $"{name}.worker{i}", priority, toleranceNs);
        }
    }

    /// <summary>The clock the scheduler's tasks run on.</summary>
    public DriveClock Clock { get; }

    /// <summary>The scheduler's name (its threads are named after it).</summary>
    public string Name { get; }

    /// <summary>
    /// How late past its deadline a tick may start so that a worker can run it in the same wake-up as
    /// others (zero: every deadline is its own wake-up). See <see cref="Create"/>.
    /// </summary>
    public TimeSpan Tolerance { get; }

    /// <summary>How many worker threads it has.</summary>
    public int WorkerCount => _workers.Length;

    /// <summary>How many tasks are running on it now.</summary>
    public int TaskCount => _workers.Sum(w => w.LiveTasks);

    /// <summary>Creates a scheduler with <paramref name="workers"/> threads on <paramref name="clock"/>.</summary>
    /// <param name="clock">The clock its tasks run on (a task's clock must be the same).</param>
    /// <param name="workers">Worker threads, 1 – 64. Default 1.</param>
    /// <param name="name">A name for its threads.</param>
    /// <param name="priority">The priority its workers ask the operating system for.</param>
    /// <param name="tolerance">
    /// How late a tick may start so that a worker can run it together with the other ticks due
    /// within that window, in one wake-up: 0 (the default) to 100 ms. Zero wakes the worker at every
    /// deadline. For a fleet of tasks started at different moments, a tolerance of a few hundred
    /// microseconds turns thousands of separate wake-ups a second into a few, which is most of the
    /// CPU a large fleet costs; every tick is then up to <paramref name="tolerance"/> late (still on
    /// its own slot, no drift, never early). The worker files deadlines in windows of half the
    /// tolerance and wakes at the earliest window's first deadline + the tolerance, by when that whole
    /// window has come; a wake-up runs its ticks in deadline order, and a new task's first tick in
    /// the wake-up that takes it over. Stops are never delayed by it (the worker winds a stopped task
    /// up at once); a condition added to a running task is first polled on its next slot, up to the
    /// tolerance late like every tick. A task whose interval is not longer than the tolerance is
    /// refused when it starts.
    /// </param>
    /// <returns>The scheduler; dispose it when done.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="clock"/> or <paramref name="name"/> is null.</exception>
    /// <exception cref="ArgumentOutOfRangeException"><paramref name="workers"/> or <paramref name="tolerance"/> out of range.</exception>
    public static DriveTaskScheduler Create(DriveClock clock, int workers = 1, string name = "DriveTaskScheduler", DriveThreadPriority priority = DriveThreadPriority.Raised, TimeSpan tolerance = default)
    {
        ArgumentNullException.ThrowIfNull(clock);
        ArgumentNullException.ThrowIfNull(name);
        ArgumentOutOfRangeException.ThrowIfLessThan(workers, 1);
        ArgumentOutOfRangeException.ThrowIfGreaterThan(workers, 64);
        if (tolerance < TimeSpan.Zero || tolerance > s_maxTolerance)
        {
            throw new ArgumentOutOfRangeException(nameof(tolerance), tolerance, $"The scheduler's tolerance must be between 0 and {s_maxTolerance.TotalMilliseconds} ms.");
        }

        return new DriveTaskScheduler(clock, workers, name, priority, tolerance);
    }

    /// <summary>Stops every task still running on the scheduler, waits for them to end and ends the workers.</summary>
    public void Dispose()
    {
        if (_disposed)
        {
            return;
        }

        _disposed = true;
        foreach (SchedulerWorker w in _workers)
        {
            w.StopAll();
        }

        foreach (SchedulerWorker w in _workers)
        {
            w.Shutdown();
        }
    }

    /// <summary>Gives a task to a worker; called when the task starts.</summary>
    internal SchedulerWorker Assign()
    {
        ObjectDisposedException.ThrowIf(_disposed, this);
        int i = (int)((uint)Interlocked.Increment(ref _nextWorker) % (uint)_workers.Length);
        return _workers[i];
    }
}
