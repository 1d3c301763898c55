namespace ClumsyCore;

/// <summary>Why a DriveTask ended (or is ending).</summary>
/// <remarks>The seed's integer <c>stopped_reason</c> is derived from this: 0, a condition id, or -1.</remarks>
public enum StopReason
{
    /// <summary>Still running.</summary>
    None = 0,

    /// <summary>The movement's <c>MoveNext()</c> returned false. <c>stopped_reason</c> 0.</summary>
    Completed,

    /// <summary>A <c>DoUntil</c> condition yielded true. <c>stopped_reason</c> is its id; drives zeroed.</summary>
    ConditionFired,

    /// <summary>The movement or a condition threw. <c>stopped_reason</c> -1; drives zeroed; <c>Wait()</c> rethrows.</summary>
    Faulted,

    /// <summary><c>stopToken</c> was set, <c>Stop()</c> was called or a cancellation token fired. <c>stopped_reason</c> -1; drives zeroed.</summary>
    StopRequested,

    /// <summary>The pilot's <c>DriveStop()</c> was called. <c>stopped_reason</c> -1; drives zeroed.</summary>
    DriveStop,

    /// <summary>The pilot's <c>SecurityCheck</c> watchdog stopped the vehicle. <c>stopped_reason</c> -1; drives zeroed.</summary>
    Watchdog,
}

/// <summary>Where a DriveTask is in its life.</summary>
public enum DriveTaskState
{
    /// <summary>Ticking.</summary>
    Running,

    /// <summary>A stop has been decided; iterators are being disposed.</summary>
    Stopping,

    /// <summary>Ended: iterators disposed, drives zeroed where the outcome requires it, <c>Wait()</c> returns.</summary>
    Ended,
}

/// <summary>How much scheduling priority the loop thread obtained from the operating system.</summary>
public enum GrantedPriority
{
    /// <summary>Not requested, or not known yet.</summary>
    Normal,

    /// <summary>A raised nice value for the loop thread (Linux <c>setpriority</c>).</summary>
    Raised,

    /// <summary>A real-time scheduling class for the loop thread (Linux <c>SCHED_FIFO</c>).</summary>
    RealTime,

    /// <summary>Requested but refused by the operating system; the loop runs at normal priority.</summary>
    Refused,

    /// <summary>Not applicable: the task runs on a virtual clock.</summary>
    Virtual,
}

/// <summary>The scheduling priority the loop thread asks for.</summary>
public enum DriveThreadPriority
{
    /// <summary>Ask for nothing.</summary>
    Normal,

    /// <summary>Ask for a raised nice value (-10); the shared scheduler's default.</summary>
    Raised,

    /// <summary>
    /// Ask for <c>SCHED_FIFO</c> (priority 20; at most 32 loop threads of a process at once), falling
    /// back to <see cref="Raised"/>. The default for a DriveTask's own threads.
    /// </summary>
    RealTime,
}
