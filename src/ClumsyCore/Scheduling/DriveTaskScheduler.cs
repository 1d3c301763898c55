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
    private readonly Worker[] _workers;

    /// <summary>The next worker to give a task to.</summary>
    private int _nextWorker;

    /// <summary>Whether the scheduler has been disposed.</summary>
    private volatile bool _disposed;

    private DriveTaskScheduler(DriveClock clock, int workers, string name, DriveThreadPriority priority)
    {
        Clock = clock;
        Name = name;
        _workers = new Worker[workers];
        for (int i = 0; i < workers; i++)
        {
            _workers[i] = new Worker(this, $"{name}.worker{i}", priority);
        }
    }

    /// <summary>The clock the scheduler's tasks run on.</summary>
    public DriveClock Clock { get; }

    /// <summary>The scheduler's name (its threads are named after it).</summary>
    public string Name { get; }

    /// <summary>How many worker threads it has.</summary>
    public int WorkerCount => _workers.Length;

    /// <summary>How many tasks are running on it now.</summary>
    public int TaskCount => _workers.Sum(w => w.LiveTasks);

    /// <summary>Creates a scheduler with <paramref name="workers"/> threads on <paramref name="clock"/>.</summary>
    /// <param name="clock">The clock its tasks run on (a task's clock must be the same).</param>
    /// <param name="workers">Worker threads, 1 – 64. Default 1.</param>
    /// <param name="name">A name for its threads.</param>
    /// <param name="priority">The priority its workers ask the operating system for.</param>
    /// <returns>The scheduler; dispose it when done.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="clock"/> is null.</exception>
    /// <exception cref="ArgumentOutOfRangeException"><paramref name="workers"/> out of range.</exception>
    public static DriveTaskScheduler Create(DriveClock clock, int workers = 1, string name = "DriveTaskScheduler", DriveThreadPriority priority = DriveThreadPriority.Raised)
    {
        ArgumentNullException.ThrowIfNull(clock);
        ArgumentNullException.ThrowIfNull(name);
        ArgumentOutOfRangeException.ThrowIfLessThan(workers, 1);
        ArgumentOutOfRangeException.ThrowIfGreaterThan(workers, 64);
        return new DriveTaskScheduler(clock, workers, name, priority);
    }

    /// <summary>Stops every task still running on the scheduler, waits for them to end and ends the workers.</summary>
    public void Dispose()
    {
        if (_disposed)
        {
            return;
        }

        _disposed = true;
        foreach (Worker w in _workers)
        {
            w.StopAll();
        }

        foreach (Worker w in _workers)
        {
            w.Shutdown();
        }
    }

    /// <summary>Gives a task to a worker; called when the task starts.</summary>
    internal Worker Assign()
    {
        ObjectDisposedException.ThrowIf(_disposed, this);
        int i = (int)((uint)Interlocked.Increment(ref _nextWorker) % (uint)_workers.Length);
        return _workers[i];
    }

    /// <summary>A unit of scheduled work: a task's movement or its conditions.</summary>
    internal abstract class Work
    {
        /// <summary>Returned by <see cref="Run"/> and <see cref="Replan"/>: the work is finished.</summary>
        public const long Finished = -1;

        /// <summary>Returned by <see cref="Run"/> and <see cref="Replan"/>: nothing to do until woken.</summary>
        public const long Idle = -2;

        protected Work(DriveTask task, int order)
        {
            Task = task;
            Order = order;
        }

        /// <summary>The task.</summary>
        public DriveTask Task { get; }

        /// <summary>0 for the movement, 1 for conditions: movement first at equal deadlines.</summary>
        public int Order { get; }

        /// <summary>Bumped at every (re)scheduling; older queue entries go stale. Worker thread only.</summary>
        public long Version { get; set; }

        /// <summary>Whether it has finished. Worker thread only.</summary>
        public bool IsFinished { get; set; }

        /// <summary>Runs at or after its deadline; returns the next deadline, <see cref="Finished"/> or <see cref="Idle"/>.</summary>
        public abstract long Run();

        /// <summary>Called when woken out of turn (a stop, a new condition); returns the next deadline, <see cref="Finished"/> or <see cref="Idle"/>.</summary>
        public abstract long Replan();
    }

    /// <summary>One worker thread and its agenda.</summary>
    internal sealed class Worker
    {
        /// <summary>Guards the agenda and the urgent list.</summary>
        private readonly Lock _lock = new();

        /// <summary>Work by (deadline, task id, order); stale entries skipped.</summary>
        private readonly PriorityQueue<(Work Work, long Version), (long Deadline, long TaskId, int Order)> _agenda = new();

        /// <summary>Work to replan at once.</summary>
        private List<Work> _urgent = [];

        /// <summary>The urgent list being processed (swapped with <see cref="_urgent"/>).</summary>
        private List<Work> _urgentSpare = [];

        /// <summary>Live tasks, to stop them on dispose.</summary>
        private readonly HashSet<DriveTask> _tasks = [];

        /// <summary>Wakes the worker.</summary>
        private readonly ClockSignal _wake;

        /// <summary>Set when the worker has ended.</summary>
        private readonly ClockSignal _exited;

        /// <summary>The scheduler.</summary>
        private readonly DriveTaskScheduler _owner;

        /// <summary>The thread.</summary>
        private readonly Thread _thread;

        /// <summary>The priority its thread asks for.</summary>
        private readonly DriveThreadPriority _asked;

        /// <summary>Whether the worker should end once its tasks have ended.</summary>
        private bool _shuttingDown;

        public Worker(DriveTaskScheduler owner, string name, DriveThreadPriority priority)
        {
            _owner = owner;
            _asked = priority;
            _wake = owner.Clock.CreateSignal();
            _exited = owner.Clock.CreateSignal();
            _thread = owner.Clock.StartThread(name, Main);
        }

        /// <summary>What the worker thread obtained from the operating system.</summary>
        public GrantedPriority Granted { get; private set; }

        /// <summary>Live tasks on this worker.</summary>
        public int LiveTasks
        {
            get
            {
                lock (_lock)
                {
                    return _tasks.Count;
                }
            }
        }

        /// <summary>Whether the calling thread is this worker.</summary>
        public bool IsCurrentThread => ReferenceEquals(Thread.CurrentThread, _thread);

        /// <summary>Adds a task's work, first due at <paramref name="deadline"/>.</summary>
        public void Add(Work work, long deadline)
        {
            lock (_lock)
            {
                ObjectDisposedException.ThrowIf(_shuttingDown, _owner);
                _tasks.Add(work.Task);
                work.Version++;
                _agenda.Enqueue((work, work.Version), (deadline, work.Task.Id, work.Order));
            }

            _wake.Set();
        }

        /// <summary>Asks for <paramref name="work"/> to be replanned at once; any thread.</summary>
        public void Urgent(Work work)
        {
            lock (_lock)
            {
                _urgent.Add(work);
            }

            _wake.Set();
        }

        /// <summary>The task has ended: forget it.</summary>
        public void Forget(DriveTask task)
        {
            lock (_lock)
            {
                _tasks.Remove(task);
            }

            _wake.Set();
        }

        public void StopAll()
        {
            DriveTask[] tasks;
            lock (_lock)
            {
                tasks = _tasks.ToArray();
            }

            foreach (DriveTask t in tasks)
            {
                t.StopCore(StopReason.StopRequested, $"the scheduler '{_owner.Name}' was disposed");
            }
        }

        public void Shutdown()
        {
            lock (_lock)
            {
                _shuttingDown = true;
            }

            _wake.Set();
            if (!IsCurrentThread)
            {
                _owner.Clock.Wait(_exited);
                _thread.Join();
            }
        }

        private void Main()
        {
            try
            {
                Granted = _owner.Clock.IsVirtual ? GrantedPriority.Virtual : ThreadTuning.Apply(_asked);
                Loop();
            }
            finally
            {
                _exited.Set();
            }
        }

        private void Loop()
        {
            DriveClock clock = _owner.Clock;
            while (true)
            {
                _wake.Reset();
                List<Work> urgent;
                lock (_lock)
                {
                    urgent = _urgent;
                    _urgent = _urgentSpare;
                    _urgentSpare = urgent;
                }

                foreach (Work w in urgent)
                {
                    if (!w.IsFinished)
                    {
                        Reschedule(w, w.Replan());
                    }
                }

                urgent.Clear();
                RunDue(clock);

                long next;
                lock (_lock)
                {
                    if (_shuttingDown && _tasks.Count == 0 && _urgent.Count == 0)
                    {
                        return;
                    }

                    next = PeekLive(out _);
                }

                if (next == long.MaxValue)
                {
                    clock.Wait(_wake);
                }
                else
                {
                    clock.WaitUntil(next, _wake);
                }
            }
        }

        /// <summary>Runs every piece of work whose deadline has come, in (deadline, task, order) order.</summary>
        private void RunDue(DriveClock clock)
        {
            while (true)
            {
                Work? due = null;
                lock (_lock)
                {
                    long deadline = PeekLive(out Work? w);
                    if (w is not null && deadline <= clock.Timestamp)
                    {
                        _agenda.Dequeue();
                        due = w;
                    }
                }

                if (due is null)
                {
                    return;
                }

                Reschedule(due, due.Run());
            }
        }

        /// <summary>The earliest live deadline (dropping stale entries); under the lock.</summary>
        private long PeekLive(out Work? work)
        {
            while (_agenda.TryPeek(out (Work Work, long Version) e, out (long Deadline, long TaskId, int Order) key))
            {
                if (e.Work.IsFinished || e.Work.Version != e.Version)
                {
                    _agenda.Dequeue();
                    continue;
                }

                work = e.Work;
                return key.Deadline;
            }

            work = null;
            return long.MaxValue;
        }

        private void Reschedule(Work w, long result)
        {
            if (result == Work.Finished)
            {
                w.IsFinished = true;
                return;
            }

            lock (_lock)
            {
                w.Version++;
                if (result != Work.Idle)
                {
                    _agenda.Enqueue((w, w.Version), (result, w.Task.Id, w.Order));
                }
            }
        }
    }
}
