namespace ClumsyCore;

/// <summary>
/// One worker thread of a <see cref="DriveTaskScheduler"/>: runs the works of many tasks from its
/// <see cref="WorkAgenda"/>, in deadline order, waking only when the earliest is due.
/// </summary>
/// <remarks>
/// The agenda is the worker thread's alone, and no lock is taken per tick. Other threads hand work
/// over through the inbox (<see cref="Add"/>) and the urgent list (<see cref="Wake"/>), under the
/// lock, and wake the worker.
/// </remarks>
internal sealed class SchedulerWorker : WorkExecutor
{
    /// <summary>Guards the inbox, the urgent list, the live tasks and the shutdown flag.</summary>
    private readonly Lock _lock = new();

    /// <summary>New work from other threads, moved to the agenda by the worker.</summary>
    private List<DriveWork> _inbox = [];

    /// <summary>The inbox being processed (swapped with <see cref="_inbox"/>).</summary>
    private List<DriveWork> _inboxSpare = [];

    /// <summary>Work to replan at once.</summary>
    private List<DriveWork> _urgent = [];

    /// <summary>The urgent list being processed (swapped with <see cref="_urgent"/>).</summary>
    private List<DriveWork> _urgentSpare = [];

    /// <summary>Live tasks, to stop them on dispose.</summary>
    private readonly HashSet<DriveTask> _tasks = [];

    /// <summary>The works, by deadline. Worker thread only.</summary>
    private readonly WorkAgenda _agenda;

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

    /// <summary>Creates the worker and starts its thread.</summary>
    /// <param name="owner">The scheduler.</param>
    /// <param name="name">The thread's name.</param>
    /// <param name="priority">The priority the thread asks for.</param>
    /// <param name="toleranceNs">The scheduler's tolerance, in nanoseconds.</param>
    public SchedulerWorker(DriveTaskScheduler owner, string name, DriveThreadPriority priority, long toleranceNs)
    {
        _owner = owner;
        _asked = priority;
        DriveClock clock = owner.Clock;
        _agenda = new WorkAgenda(() => clock.Timestamp, toleranceNs);
        _wake = clock.CreateSignal();
        _exited = clock.CreateSignal();
        _thread = clock.StartThread(name, Main);
    }

    /// <inheritdoc/>
    public override bool IsShared => true;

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

    /// <inheritdoc/>
    public override bool IsCurrentThread => ReferenceEquals(Thread.CurrentThread, _thread);

    /// <inheritdoc/>
    /// <exception cref="ObjectDisposedException">The scheduler is being disposed and the work's task is not one of the worker's yet.</exception>
    public override void Add(DriveWork work)
    {
        lock (_lock)
        {
            // A task's works are added after its movement, which registers the task (the task cannot end
            // before every added work has finished, so this never registers an ended task).
            if (_tasks.Add(work.Task) && _shuttingDown)
            {
                _tasks.Remove(work.Task);
                throw new ObjectDisposedException(_owner.Name);
            }

            work.IsAdded = true;
            _inbox.Add(work);
        }

        WakeUnlessSelf();
    }

    /// <inheritdoc/>
    public override void Wake(DriveWork work)
    {
        lock (_lock)
        {
            if (!work.IsAdded)
            {
                return;
            }

            _urgent.Add(work);
        }

        WakeUnlessSelf();
    }

    /// <inheritdoc/>
    public override void TaskEnded(DriveTask task)
    {
        lock (_lock)
        {
            _tasks.Remove(task);
        }

        WakeUnlessSelf();
    }

    /// <summary>Stops every live task (as <c>stopToken</c> would).</summary>
    public void StopAll()
    {
        DriveTask[] tasks;
        lock (_lock)
        {
            tasks = [.. _tasks];
        }

        foreach (DriveTask t in tasks)
        {
            t.StopCore(StopReason.StopRequested, $"the scheduler '{_owner.Name}' was disposed");
        }
    }

    /// <summary>Refuses new tasks, stops any added since <see cref="StopAll"/>, and waits for the thread to end once its tasks have.</summary>
    public void Shutdown()
    {
        DriveTask[] stragglers;
        lock (_lock)
        {
            _shuttingDown = true;
            stragglers = [.. _tasks];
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
        EnterThread();
        try
        {
            Granted = _owner.Clock.IsVirtual ? GrantedPriority.Virtual : ThreadTuning.Apply(_asked);
            Loop();
        }
        finally
        {
            ThreadTuning.Release(Granted);
            LeaveThread();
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
            _agenda.RunDue();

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

            long next = _agenda.NextWake();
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
        List<DriveWork> inbox;
        List<DriveWork> urgent;
        lock (_lock)
        {
            inbox = _inbox;
            _inbox = _inboxSpare;
            _inboxSpare = inbox;
            urgent = _urgent;
            _urgent = _urgentSpare;
            _urgentSpare = urgent;
        }

        foreach (DriveWork w in inbox)
        {
            long deadline = w.Replan();
            if (_agenda.HasTolerance && deadline != DriveWork.Finished && deadline != DriveWork.Idle)
            {
                // A task's first tick runs in the wake-up that takes it over (docs/ARCHITECTURE.md, "The tick engine": the first
                // MoveNext happens at start), not once the window its deadline falls in has come,
                // which another task's later deadline there could hold back by up to the tolerance.
                // (Without a tolerance a bucket holds one deadline, and it runs just below.)
                long now = clock.Timestamp;
                if (deadline <= now)
                {
                    w.Version++;
                    _agenda.Reschedule(w, w.Run(ref now));
                    continue;
                }
            }

            _agenda.Reschedule(w, deadline);
        }

        inbox.Clear();
        foreach (DriveWork w in urgent)
        {
            if (!w.IsFinished)
            {
                _agenda.Reschedule(w, w.Replan());
            }
        }

        urgent.Clear();
    }
}
