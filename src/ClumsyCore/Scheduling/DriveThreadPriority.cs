namespace ClumsyCore;

/// <summary>The scheduling priority the loop thread asks for.</summary>
public enum DriveThreadPriority
{
    /// <summary>Ask for nothing.</summary>
    Normal,

    /// <summary>Ask for a raised nice value (-10); the default.</summary>
    Raised,

    /// <summary>Ask for <c>SCHED_FIFO</c> (priority 20), falling back to <see cref="Raised"/>. The precision option.</summary>
    RealTime,
}
