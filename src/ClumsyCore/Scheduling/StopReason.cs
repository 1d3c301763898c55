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
