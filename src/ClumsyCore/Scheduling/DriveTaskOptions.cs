using Microsoft.Extensions.Logging;

namespace ClumsyCore;

/// <summary>Options for one DriveTask; everything left unset comes from the movement's pilot or from <see cref="Configuration.conf"/>.</summary>
/// <remarks>Immutable once built; share an instance freely across threads.</remarks>
public sealed class DriveTaskOptions
{
    /// <summary>The default options: the pilot's (or the real-time) clock, <see cref="Configuration.conf"/>'s interval.</summary>
    public static DriveTaskOptions Default { get; } = new();

    /// <summary>
    /// The clock to run on. Default: the clock of the pilot the movement drives, else
    /// <see cref="DriveClock.RealTime"/>. Must be the pilot's clock when the movement is bound to a pilot.
    /// </summary>
    public DriveClock? Clock { get; init; }

    /// <summary>The tick period. Default: <see cref="Configuration.DriveTaskInterval"/> in force when the task starts. Range 50 µs – 1 s.</summary>
    public TimeSpan? Interval { get; init; }

    /// <summary>A name for logs, statistics and errors. Default: <c>DriveTask#N</c>.</summary>
    public string? Name { get; init; }

    /// <summary>Where to log overruns, stops and likely mistakes. Default: <see cref="DriveTask.LoggerFactory"/>.</summary>
    public ILogger? Logger { get; init; }

    /// <summary>
    /// The priority the loop threads (the movement's and the conditions') ask the operating system for.
    /// Default: <see cref="DriveThreadPriority.RealTime"/> — <c>SCHED_FIFO</c> where the process may
    /// have it and while fewer than 32 loops of the process hold it, else a nice value of −10, else
    /// nothing; <see cref="DriveTaskStatistics.Priority"/> says which. Ignored on a shared scheduler
    /// (its workers have their own) and on a virtual clock.
    /// </summary>
    public DriveThreadPriority Priority { get; init; } = DriveThreadPriority.RealTime;

    /// <summary>
    /// How long before each deadline the loop stops sleeping and spins, on a real-time clock, so that
    /// a late wake-up from the operating system does not make the tick late. Default (null): the
    /// clock's own <see cref="DriveClock.Spin"/> if it has one, else an adaptive spin: it starts at
    /// 1 % of the interval (at most 200 µs) and then follows the wake-up lateness this host actually
    /// shows the loop (the 99.5th percentile of its recent wake-ups plus 10 µs, re-estimated every 256
    /// ticks, at most 2.5 % of the interval and 2 ms), so that ticks start within a few microseconds
    /// of their deadline on a quiet host and a noisy one alike. The default spins of all running
    /// tasks together may cost at most 10 % of one core: a task started when that budget is used up
    /// starts without a spin and takes share only as it comes free (<see cref="DriveTask.Spin"/> tells what a task got). <see cref="TimeSpan.Zero"/> never
    /// spins (the lowest CPU; ticks then start as late as the operating system wakes the thread,
    /// typically 50–300 µs on a virtual machine). Ignored on a virtual clock and on a shared
    /// scheduler (whose workers never spin). Range: 0 to half the interval. This is the Linux
    /// behaviour; off Linux the clock's fallback sleeps in whole milliseconds and spins the last
    /// 2 ms before every deadline whatever this says.
    /// </summary>
    public TimeSpan? Spin { get; init; }

    /// <summary>
    /// A shared scheduler to run on instead of dedicated threads (for fleets and large simulations);
    /// its clock must be the task's. Default: null, a thread per task and one for its conditions.
    /// </summary>
    public DriveTaskScheduler? Scheduler { get; init; }

    /// <summary>The pilot to report to, overriding the movement's; set by the pilot layer.</summary>
    internal IDriveTaskListener? Listener { get; init; }
}
