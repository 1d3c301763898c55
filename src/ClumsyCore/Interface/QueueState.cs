namespace ClumsyCore;

/// <summary>Where a <see cref="SimpleAgvInterface"/> queue is as a whole.</summary>
public enum QueueState
{
    /// <summary>No row is waiting or running.</summary>
    Idle,

    /// <summary>A row is running, or rows are waiting and will run.</summary>
    Running,

    /// <summary>Held by <see cref="SimpleAgvInterface.Pause"/> before its next row.</summary>
    Paused,

    /// <summary>
    /// Held after a safety stop (the watchdog, <c>DriveStop</c>, or drives that failed to zero) failed a
    /// row: the vehicle does not move on by itself. Waiting rows stay waiting until
    /// <see cref="SimpleAgvInterface.Resume"/>.
    /// </summary>
    Halted,
}
