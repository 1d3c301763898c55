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

    /// <summary>The longest tolerance <see cref="Create"/> accepts.</summary>
    private static readonly TimeSpan s_maxTolerance = TimeSpan.FromMilliseconds(100);

    private DriveTaskScheduler(DriveClock clock, int workers, string name, DriveThreadPriority priority, TimeSpan tolerance)
    {
        Clock = clock;
        Name = name;
        Tolerance = tolerance;
        long toleranceNs = DriveClock.ToNanoseconds(tolerance);
        _workers = new Worker[workers];
        for (int i = 0; i < workers; i++)
        {
            _workers[i] = new Worker(this, $"{name}.worker{i}", priority, toleranceNs);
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
            SortKey = (task.Id * 2) + order;
        }

        /// <summary>Orders work due at one instant: by task id, the movement before the conditions.</summary>
        public long SortKey { get; }

        /// <summary>The task.</summary>
        public DriveTask Task { get; }

        /// <summary>0 for the movement, 1 for conditions: movement first at equal deadlines.</summary>
        public int Order { get; }

        /// <summary>Bumped at every (re)scheduling; older queue entries go stale. Worker thread only.</summary>
        public long Version { get; set; }

        /// <summary>Whether it has finished. Worker thread only.</summary>
        public bool IsFinished { get; set; }

        /// <summary>Runs at or after its deadline; returns the next deadline, <see cref="Finished"/> or <see cref="Idle"/>.</summary>
        /// <param name="now">The clock, read just before; set to a reading taken after the work ran.</param>
        public abstract long Run(ref long now);

        /// <summary>Called when woken out of turn (a stop, a new condition); returns the next deadline, <see cref="Finished"/> or <see cref="Idle"/>.</summary>
        public abstract long Replan();
    }

    /// <summary>One worker thread and its agenda.</summary>
    /// <remarks>
    /// The agenda is the worker thread's alone: one bucket per window of deadlines (one deadline
    /// without a tolerance, half the tolerance with one), holding the work due then in (deadline, task
    /// id, order) order, and a heap of the buckets' windows. Tasks that share a window (a simulation's
    /// tasks started at one instant, a real-time fleet's ticks within a wake-up) cost one heap
    /// operation per window, not one per task; a bucket whose works come back in phase is filed again
    /// as it is; no lock is taken per tick. Other threads hand work over through the inbox and the
    /// urgent list, under the lock, and wake the worker.
    /// </remarks>
    internal sealed class Worker
    {
        /// <summary>Guards the inbox, the urgent list, the live tasks and the shutdown flag.</summary>
        private readonly Lock _lock = new();

        /// <summary>New work from other threads (work, first deadline), moved to the agenda by the worker.</summary>
        private List<(Work Work, long Deadline)> _inbox = [];

        /// <summary>The inbox being processed (swapped with <see cref="_inbox"/>).</summary>
        private List<(Work Work, long Deadline)> _inboxSpare = [];

        /// <summary>Work to replan at once.</summary>
        private List<Work> _urgent = [];

        /// <summary>The urgent list being processed (swapped with <see cref="_urgent"/>).</summary>
        private List<Work> _urgentSpare = [];

        /// <summary>Live tasks, to stop them on dispose.</summary>
        private readonly HashSet<DriveTask> _tasks = [];

        /// <summary>Tasks that ended before their <see cref="Add"/> ran (stopped between being assigned and added): not to be added.</summary>
        private readonly HashSet<DriveTask> _endedBeforeAdd = [];

        /// <summary>The buckets by window (see <see cref="WindowOf"/>). Worker thread only.</summary>
        private readonly Dictionary<long, Bucket> _buckets = [];

        /// <summary>The buckets' windows, earliest first. Worker thread only.</summary>
        private readonly PriorityQueue<Bucket, long> _deadlines = new();

        /// <summary>Emptied buckets for reuse. Worker thread only.</summary>
        private readonly Stack<Bucket> _spareBuckets = new();

        /// <summary>The bucket last added to (most work due next goes to the same one). Worker thread only.</summary>
        private Bucket? _lastBucket;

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

        /// <summary>How late, in nanoseconds, the worker may wake to run several deadlines in one go.</summary>
        private readonly long _toleranceNs;

        /// <summary>
        /// How wide a bucket's window of deadlines is: 1 ns without a tolerance (a bucket per
        /// deadline, as a simulation's tasks started at one instant share them); half the tolerance
        /// with one, so that the ticks of a real-time fleet, whose deadlines all differ, share a few
        /// buckets per wake-up instead of costing a heap and a dictionary operation each.
        /// </summary>
        private readonly long _windowNs;

        /// <summary>Whether the worker should end once its tasks have ended.</summary>
        private bool _shuttingDown;

        public Worker(DriveTaskScheduler owner, string name, DriveThreadPriority priority, long toleranceNs)
        {
            _owner = owner;
            _asked = priority;
            _toleranceNs = toleranceNs;
            _windowNs = Math.Max(1, toleranceNs / 2);
            _wake = owner.Clock.CreateSignal();
            _exited = owner.Clock.CreateSignal();
            _thread = owner.Clock.StartThread(name, Main);
        }

        /// <summary>The worker whose thread this is, or null.</summary>
        [ThreadStatic]
        private static Worker? t_worker;

        /// <summary>The task whose movement or conditions the worker is running now (worker thread only): a field, not a thread-static, since it changes on every tick.</summary>
        internal DriveTask? Running;

        /// <summary>The task running on the calling thread, if it is a worker.</summary>
        public static DriveTask? RunningOnThisThread => t_worker?.Running;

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
                if (!_endedBeforeAdd.Remove(work.Task))
                {
                    _tasks.Add(work.Task);
                }

                _inbox.Add((work, deadline));
            }

            WakeUnlessSelf();
        }

        /// <summary>Asks for <paramref name="work"/> to be replanned at once; any thread.</summary>
        public void Urgent(Work work)
        {
            lock (_lock)
            {
                _urgent.Add(work);
            }

            WakeUnlessSelf();
        }

        /// <summary>The task has ended: forget it.</summary>
        public void Forget(DriveTask task)
        {
            lock (_lock)
            {
                if (!_tasks.Remove(task))
                {
                    // Stopped (and wound up through the urgent list) before its Add ran.
                    _endedBeforeAdd.Add(task);
                }
            }

            WakeUnlessSelf();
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
            DriveTask[] stragglers;
            lock (_lock)
            {
                _shuttingDown = true;
                stragglers = _tasks.ToArray();
            }

            // A task added after StopAll took its copy (it passed Assign just before the scheduler
            // was disposed) is stopped here: from now on no task can be added.
            foreach (DriveTask t in stragglers)
            {
                t.StopCore(StopReason.StopRequested, $"the scheduler '{_owner.Name}' was disposed");
            }

            _wake.Set();
            if (!IsCurrentThread)
            {
                _owner.Clock.Wait(_exited);
                _thread.Join();
            }
        }

        /// <summary>Wakes the worker, unless this is the worker (it looks at its inbox before it sleeps).</summary>
        private void WakeUnlessSelf()
        {
            if (!IsCurrentThread)
            {
                _wake.Set();
            }
        }

        private void Main()
        {
            t_worker = this;
            try
            {
                Granted = _owner.Clock.IsVirtual ? GrantedPriority.Virtual : ThreadTuning.Apply(_asked);
                Loop();
            }
            finally
            {
                t_worker = null;
                _exited.Set();
            }
        }

        private void Loop()
        {
            DriveClock clock = _owner.Clock;
            while (true)
            {
                _wake.Reset();
                TakeHandedOver(clock);
                RunDue(clock);

                lock (_lock)
                {
                    if (_inbox.Count > 0 || _urgent.Count > 0)
                    {
                        // Handed over while running (by the worker itself, or just before the reset).
                        continue;
                    }

                    if (_shuttingDown && _tasks.Count == 0)
                    {
                        return;
                    }
                }

                long next = NextWake();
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

        /// <summary>Moves new work to the agenda and replans urgent work.</summary>
        private void TakeHandedOver(DriveClock clock)
        {
            List<(Work Work, long Deadline)> inbox;
            List<Work> urgent;
            lock (_lock)
            {
                inbox = _inbox;
                _inbox = _inboxSpare;
                _inboxSpare = inbox;
                urgent = _urgent;
                _urgent = _urgentSpare;
                _urgentSpare = urgent;
            }

            foreach ((Work w, long deadline) in inbox)
            {
                w.Version++;
                if (_toleranceNs > 0)
                {
                    // A task's first tick runs in the wake-up that takes it over (docs/ARCHITECTURE.md, "The tick engine": the first
                    // MoveNext happens at start), not once the window its deadline falls in has come,
                    // which another task's later deadline there could hold back by up to the tolerance.
                    // (Without a tolerance a bucket holds one deadline, and it runs just below.)
                    long now = clock.Timestamp;
                    if (deadline <= now)
                    {
                        Reschedule(w, w.Run(ref now));
                        continue;
                    }
                }

                Schedule(w, deadline);
            }

            inbox.Clear();
            foreach (Work w in urgent)
            {
                if (!w.IsFinished)
                {
                    Reschedule(w, w.Replan());
                }
            }

            urgent.Clear();
        }

        /// <summary>
        /// Runs every bucket whose deadlines have all come, each in (deadline, task, order) order.
        /// </summary>
        private void RunDue(DriveClock clock)
        {
            long now = clock.Timestamp;
            while (_deadlines.TryPeek(out Bucket? bucket, out long window) && bucket.MaxDeadline <= now)
            {
                _deadlines.Dequeue();
                _buckets.Remove(window);
                if (ReferenceEquals(_lastBucket, bucket))
                {
                    _lastBucket = null;
                }

                if (bucket.SortIfNeeded())
                {
                    now = clock.Timestamp;
                }

                // The works whose next deadline falls in the same window as the first one's (ticks in
                // phase: the common case) stay in this bucket, and the bucket is filed again under that
                // window: no entry moves, only its version and deadline are updated in place.
                Entry[] items = bucket.Items;
                int count = bucket.Count;
                bool ran = false;
                int kept = 0;
                long keptWindow = 0, min = 0, max = 0, lastDeadline = 0, lastKey = 0;
                bool unsorted = false;
                for (int i = 0; i < count; i++)
                {
                    ref Entry e = ref items[i];
                    Work w = e.Work;
                    if (w.IsFinished || w.Version != e.Version)
                    {
                        continue;
                    }

                    ran = true;
                    long result = w.Run(ref now);
                    if (result == Work.Finished)
                    {
                        w.IsFinished = true;
                        continue;
                    }

                    long version = ++w.Version;
                    if (result == Work.Idle)
                    {
                        continue;
                    }

                    long resultWindow = WindowOf(result);
                    if (kept == 0)
                    {
                        keptWindow = resultWindow;
                        min = max = result;
                    }
                    else if (resultWindow != keptWindow)
                    {
                        Schedule(w, result);
                        continue;
                    }
                    else
                    {
                        min = Math.Min(min, result);
                        max = Math.Max(max, result);
                        unsorted |= result < lastDeadline || (result == lastDeadline && e.SortKey < lastKey);
                    }

                    (lastDeadline, lastKey) = (result, e.SortKey);
                    if (kept == i)
                    {
                        e.Version = version;
                        e.Deadline = result;
                    }
                    else
                    {
                        items[kept] = new Entry(w, version, e.SortKey, result);
                    }

                    kept++;
                }

                if (kept > 0)
                {
                    bucket.Truncate(kept, min, max, unsorted);
                    Refile(bucket, keptWindow);
                }
                else
                {
                    bucket.Clear();
                    _spareBuckets.Push(bucket);
                }

                if (!ran)
                {
                    // Only stale entries: nothing read the clock since the last reading.
                    now = clock.Timestamp;
                }
            }
        }

        /// <summary>
        /// Files a bucket that was just run under its entries' next window, or appends them to the
        /// bucket already filed there.
        /// </summary>
        private void Refile(Bucket bucket, long window)
        {
            if (_buckets.TryGetValue(window, out Bucket? existing))
            {
                Entry[] items = bucket.Items;
                for (int i = 0; i < bucket.Count; i++)
                {
                    existing.Add(items[i]);
                }

                bucket.Clear();
                _spareBuckets.Push(bucket);
                return;
            }

            bucket.Window = window;
            _buckets.Add(window, bucket);
            _deadlines.Enqueue(bucket, window);
        }

        /// <summary>The window a deadline falls in (windows are <see cref="_windowNs"/> wide and never overlap).</summary>
        private long WindowOf(long deadline)
        {
            long w = deadline / _windowNs;
            return deadline < 0 && w * _windowNs != deadline ? w - 1 : w;
        }

        /// <summary>
        /// When to wake next, or <see cref="long.MaxValue"/> for nothing planned: at the earliest
        /// bucket's last deadline without a tolerance (each bucket holds one deadline then); with one,
        /// at its first deadline + the tolerance, by when every deadline of the bucket has come (a
        /// window is half the tolerance) — so the ticks due in between run in the same wake-up, each
        /// at most the tolerance late.
        /// </summary>
        private long NextWake()
        {
            if (!_deadlines.TryPeek(out Bucket? b, out _))
            {
                return long.MaxValue;
            }

            long patient = b.MinDeadline > long.MaxValue - _toleranceNs ? long.MaxValue - 1 : b.MinDeadline + _toleranceNs;
            return Math.Max(patient, b.MaxDeadline);
        }

        private void Reschedule(Work w, long result)
        {
            if (result == Work.Finished)
            {
                w.IsFinished = true;
                return;
            }

            w.Version++;
            if (result != Work.Idle)
            {
                Schedule(w, result);
            }
        }

        /// <summary>Puts <paramref name="w"/> (at its current version) in the bucket of <paramref name="deadline"/>'s window.</summary>
        private void Schedule(Work w, long deadline)
        {
            long window = WindowOf(deadline);
            Bucket? b = _lastBucket;
            if (b is null || b.Window != window)
            {
                if (!_buckets.TryGetValue(window, out b))
                {
                    b = _spareBuckets.Count > 0 ? _spareBuckets.Pop() : new Bucket();
                    b.Window = window;
                    _buckets.Add(window, b);
                    _deadlines.Enqueue(b, window);
                }

                _lastBucket = b;
            }

            b.Add(new Entry(w, w.Version, w.SortKey, deadline));
        }

        /// <summary>An agenda entry: the work, the version it was scheduled at (older ones are stale) and its deadline.</summary>
        private struct Entry(Work work, long version, long sortKey, long deadline)
        {
            /// <summary>The work.</summary>
            public readonly Work Work = work;

            /// <summary>The work's version when it was filed; a different one now makes the entry stale.</summary>
            public long Version = version;

            /// <summary>The work's order within one instant.</summary>
            public readonly long SortKey = sortKey;

            /// <summary>When the work is due.</summary>
            public long Deadline = deadline;
        }

        /// <summary>The work due in one window of deadlines (one deadline without a tolerance).</summary>
        private sealed class Bucket
        {
            /// <summary>Orders entries by deadline, then (task id, order): movement before conditions, lower ids first.</summary>
            private static readonly Comparer<Entry> s_byTask = Comparer<Entry>.Create(static (a, b) => a.Deadline != b.Deadline ? a.Deadline.CompareTo(b.Deadline) : a.SortKey.CompareTo(b.SortKey));

            /// <summary>Whether <see cref="Items"/> is out of (deadline, task, order) order.</summary>
            private bool _unsorted;

            /// <summary>The window (see <see cref="WindowOf"/>).</summary>
            public long Window { get; set; }

            /// <summary>The earliest deadline of the entries (meaningful when there are some).</summary>
            public long MinDeadline { get; private set; }

            /// <summary>The latest deadline of the entries: the bucket runs once it has come.</summary>
            public long MaxDeadline { get; private set; }

            /// <summary>The entries (the first <see cref="Count"/>).</summary>
            public Entry[] Items { get; private set; } = new Entry[4];

            /// <summary>How many entries.</summary>
            public int Count { get; private set; }

            public void Add(Entry e)
            {
                if (Count == Items.Length)
                {
                    Entry[] bigger = new Entry[Items.Length * 2];
                    Array.Copy(Items, bigger, Count);
                    Items = bigger;
                }

                if (Count == 0)
                {
                    MinDeadline = MaxDeadline = e.Deadline;
                }
                else
                {
                    ref Entry last = ref Items[Count - 1];
                    _unsorted |= e.Deadline < last.Deadline || (e.Deadline == last.Deadline && e.SortKey < last.SortKey);
                    MinDeadline = Math.Min(MinDeadline, e.Deadline);
                    MaxDeadline = Math.Max(MaxDeadline, e.Deadline);
                }

                Items[Count++] = e;
            }

            /// <summary>Sorts the entries if they were added out of order; true if it sorted (time passed).</summary>
            public bool SortIfNeeded()
            {
                if (!_unsorted)
                {
                    return false;
                }

                Array.Sort(Items, 0, Count, s_byTask);
                _unsorted = false;
                return true;
            }

            /// <summary>Keeps the first <paramref name="count"/> entries, whose deadlines span <paramref name="min"/> to <paramref name="max"/>.</summary>
            public void Truncate(int count, long min, long max, bool unsorted)
            {
                Array.Clear(Items, count, Count - count);
                Count = count;
                MinDeadline = min;
                MaxDeadline = max;
                _unsorted = unsorted;
            }

            public void Clear()
            {
                Array.Clear(Items, 0, Count);
                Count = 0;
                _unsorted = false;
            }
        }
    }
}
