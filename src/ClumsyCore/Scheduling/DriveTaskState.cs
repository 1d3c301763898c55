namespace ClumsyCore;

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
