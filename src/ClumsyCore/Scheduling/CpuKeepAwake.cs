namespace ClumsyCore;

/// <summary>
/// Keeps CPUs from idling while the DriveTasks that asked for it run
/// (<see cref="DriveTaskOptions.KeepCpuAwake"/>): one lowest-priority (SCHED_IDLE) thread per kept
/// CPU, pinned to it, yields in a loop, so that the CPU never halts and a loop thread pinned there
/// is woken without the delay of resuming a halted CPU (on a virtual machine the host's, on
/// hardware a deep idle state's). Any other runnable thread takes the CPU from it at once.
/// </summary>
/// <remarks>
/// Thread-safe. Counted per CPU: the first task on a CPU starts its thread, the last one to leave
/// stops it and waits until it has ended, so no thread outlives the tasks that asked for it.
/// </remarks>
internal static class CpuKeepAwake
{
    private static readonly Lock s_lock = new();

    /// <summary>The CPUs kept awake now and their keepers. Under <see cref="s_lock"/>.</summary>
    private static readonly Dictionary<int, Keeper> s_keepers = [];

    /// <summary>Keeper threads that have started and not yet ended.</summary>
    private static int s_liveThreads;

    /// <summary>Keeper threads that have started and not yet ended (for tests: 0 once every task that asked has ended).</summary>
    public static int LiveThreads => Volatile.Read(ref s_liveThreads);

    /// <summary>How many CPUs are being kept awake now.</summary>
    public static int KeptCpus
    {
        get
        {
            lock (s_lock)
            {
                return s_keepers.Count;
            }
        }
    }

    /// <summary>
    /// Pins the calling thread to the highest-numbered CPU it may run on and keeps that CPU awake.
    /// Returns the CPU, or -1 when this cannot be done here (not Linux, the affinity refused); then
    /// nothing was changed.
    /// </summary>
    public static int AcquireForCurrentThread()
    {
        if (!LinuxNative.IsSupported)
        {
            return -1;
        }

        int cpu = LinuxNative.LastAllowedCpu();
        if (cpu < 0 || !LinuxNative.TryPinThread(cpu))
        {
            return -1;
        }

        lock (s_lock)
        {
            if (s_keepers.TryGetValue(cpu, out Keeper? keeper))
            {
                keeper.Users++;
            }
            else
            {
                keeper = new Keeper(cpu);
                s_keepers.Add(cpu, keeper);
                keeper.Start();
            }
        }

        return cpu;
    }

    /// <summary>Gives back one <see cref="AcquireForCurrentThread"/> of <paramref name="cpu"/>; the last one waits for its keeper to end.</summary>
    public static void Release(int cpu)
    {
        Keeper? ending = null;
        lock (s_lock)
        {
            if (s_keepers.TryGetValue(cpu, out Keeper? keeper) && --keeper.Users == 0)
            {
                s_keepers.Remove(cpu);
                ending = keeper;
            }
        }

        ending?.StopAndJoin();
    }

    /// <summary>The thread that keeps one CPU busy.</summary>
    private sealed class Keeper(int cpu)
    {
        private Thread? _running;

        private volatile bool _stop;

        /// <summary>Tasks keeping this CPU awake. Under <see cref="s_lock"/>.</summary>
        public int Users { get; set; } = 1;

        public void Start()
        {
            _running = new Thread(Run) { IsBackground = true, Name = $"Clumsy.KeepAwake.cpu{cpu}" };
            _running.Start();
        }

        public void StopAndJoin()
        {
            _stop = true;
            _running?.Join();
        }

        private void Run()
        {
            Interlocked.Increment(ref s_liveThreads);
            try
            {
                // Pinned first: a keeper on another CPU would only burn that one. Below every nice level
                // (or nice 19 if SCHED_IDLE is refused), so that anything else that wants the CPU gets it.
                if (!LinuxNative.TryPinThread(cpu))
                {
                    return;
                }

                if (!LinuxNative.TrySetThreadIdle())
                {
                    LinuxNative.TrySetThreadNice(19);
                }

                while (!_stop)
                {
                    // A system call each round: the thread stays where the garbage collector can stop it.
                    Thread.Yield();
                }
            }
            finally
            {
                Interlocked.Decrement(ref s_liveThreads);
            }
        }
    }
}
