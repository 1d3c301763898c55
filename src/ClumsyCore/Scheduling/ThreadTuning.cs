namespace ClumsyCore;

/// <summary>
/// Asks the operating system for a better priority for the calling thread: a loop's (its movement or
/// its conditions), a shared worker's, or a pilot's watchdog's. Never throws; says what was granted.
/// </summary>
/// <remarks>
/// <para><b>Loops.</b> <see cref="DriveThreadPriority.RealTime"/> asks for <c>SCHED_FIFO</c> at
/// <see cref="LoopFifoPriority"/>, falling back to a nice value of −10 (<see cref="GrantedPriority.Raised"/>)
/// where the process may not have it, and to nothing (<see cref="GrantedPriority.Refused"/>) where it
/// may not raise either. At most <see cref="MaxFifoLoops"/> threads of a process hold <c>SCHED_FIFO</c>
/// this way at once; past that a thread falls back to the nice value, so that a process with hundreds
/// of dedicated loops cannot keep the garbage collector, which runs at normal priority, off the CPU
/// (docs/ARCHITECTURE.md, "Priority"). A thread that got <c>SCHED_FIFO</c> gives its place back with
/// <see cref="Release"/> when it ends.</para>
/// <para><b>The watchdog</b> asks for <c>SCHED_FIFO</c> at <see cref="WatchdogFifoPriority"/>, above
/// every loop, and otherwise a nice value above theirs (−15): a movement spinning in
/// <c>MoveNext()</c> cannot starve the thread that stops it. It does not count against the loops' limit.</para>
/// </remarks>
internal static class ThreadTuning
{
    /// <summary>The <c>SCHED_FIFO</c> priority of loop threads and shared workers.</summary>
    public const int LoopFifoPriority = 20;

    /// <summary>The <c>SCHED_FIFO</c> priority of watchdog threads: above every loop.</summary>
    public const int WatchdogFifoPriority = 30;

    /// <summary>The nice value of a raised loop.</summary>
    private const int LoopNice = -10;

    /// <summary>The nice value of a watchdog without <c>SCHED_FIFO</c>: above a raised loop.</summary>
    private const int WatchdogNice = -15;

    /// <summary>How many loop threads of the process may hold <c>SCHED_FIFO</c> at once.</summary>
    public const int MaxFifoLoops = 32;

    /// <summary>Loop threads holding <c>SCHED_FIFO</c> now.</summary>
    private static int s_fifoLoops;

    /// <summary>Loop threads holding <c>SCHED_FIFO</c> now (for tests and diagnostics).</summary>
    internal static int FifoLoops => Volatile.Read(ref s_fifoLoops);

    /// <summary>Applies <paramref name="asked"/> to the calling loop thread; never throws.</summary>
    /// <param name="asked">What the task or scheduler asks for.</param>
    /// <returns>What was granted; pass it to <see cref="Release"/> when the thread ends.</returns>
    public static GrantedPriority Apply(DriveThreadPriority asked) => ApplyAs(asked, LinuxNative.IsSupported);

    /// <summary>
    /// As <see cref="Apply(DriveThreadPriority)"/>, with the Linux calls only where <paramref name="native"/> is true:
    /// false takes the portable path (.NET thread priorities) even on Linux, so that tests can run it there.
    /// </summary>
    internal static GrantedPriority ApplyAs(DriveThreadPriority asked, bool native)
    {
        if (!native)
        {
            try
            {
                Thread.CurrentThread.Priority = asked == DriveThreadPriority.Normal ? ThreadPriority.Normal : ThreadPriority.AboveNormal;
            }
            catch (ThreadStateException)
            {
                return GrantedPriority.Refused;
            }

            return asked == DriveThreadPriority.Normal ? GrantedPriority.Normal : GrantedPriority.Raised;
        }

        try
        {
            LinuxNative.TrySetMinimalTimerSlack();
            if (asked == DriveThreadPriority.RealTime && TakeFifoPlace())
            {
                bool fifo = false;
                try
                {
                    fifo = LinuxNative.TrySetThreadFifo(LoopFifoPriority);
                }
                finally
                {
                    if (!fifo)
                    {
                        Interlocked.Decrement(ref s_fifoLoops); // refused, or the call failed: the place goes back
                    }
                }

                if (fifo)
                {
                    return GrantedPriority.RealTime;
                }
            }

            if (asked != DriveThreadPriority.Normal)
            {
                return LinuxNative.TrySetThreadNice(LoopNice) ? GrantedPriority.Raised : GrantedPriority.Refused;
            }
        }
        catch (Exception ex) when (ex is DllNotFoundException or EntryPointNotFoundException)
        {
            return GrantedPriority.Refused;
        }

        return GrantedPriority.Normal;
    }

    /// <summary>Gives back the calling thread's place among the <c>SCHED_FIFO</c> loops, if <paramref name="granted"/> is one.</summary>
    /// <param name="granted">What <see cref="Apply"/> returned on this thread.</param>
    public static void Release(GrantedPriority granted)
    {
        if (granted == GrantedPriority.RealTime)
        {
            Interlocked.Decrement(ref s_fifoLoops);
        }
    }

    /// <summary>Raises the calling watchdog thread above every loop; never throws.</summary>
    /// <returns>What was granted.</returns>
    public static GrantedPriority ApplyWatchdog() => ApplyWatchdogAs(LinuxNative.IsSupported);

    /// <summary>As <see cref="ApplyWatchdog()"/>; <paramref name="native"/> false takes the portable path even on Linux, for tests.</summary>
    internal static GrantedPriority ApplyWatchdogAs(bool native)
    {
        if (!native)
        {
            return ApplyAs(DriveThreadPriority.Raised, native: false);
        }

        try
        {
            LinuxNative.TrySetMinimalTimerSlack();
            if (LinuxNative.TrySetThreadFifo(WatchdogFifoPriority))
            {
                return GrantedPriority.RealTime;
            }

            return LinuxNative.TrySetThreadNice(WatchdogNice) ? GrantedPriority.Raised : GrantedPriority.Refused;
        }
        catch (Exception ex) when (ex is DllNotFoundException or EntryPointNotFoundException)
        {
            return GrantedPriority.Refused;
        }
    }

    /// <summary>Takes a place among the <c>SCHED_FIFO</c> loops if one is free.</summary>
    private static bool TakeFifoPlace()
    {
        int current = Volatile.Read(ref s_fifoLoops);
        while (current < MaxFifoLoops)
        {
            int seen = Interlocked.CompareExchange(ref s_fifoLoops, current + 1, current);
            if (seen == current)
            {
                return true;
            }

            current = seen;
        }

        return false;
    }
}
