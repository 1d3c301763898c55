namespace Clumsy.Sim.Missions;

/// <summary>What stopped the vehicle.</summary>
internal enum StopKind
{
    /// <summary>A <c>DoUntil</c> condition fired.</summary>
    Condition,

    /// <summary>The watchdog, DriveStop or a stop request.</summary>
    Stopped,

    /// <summary>The movement threw.</summary>
    Faulted,
}
