namespace ClumsyCore;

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
