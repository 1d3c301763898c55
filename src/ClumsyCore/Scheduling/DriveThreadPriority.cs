namespace ClumsyCore;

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
