namespace Clumsy.Hosting;

/// <summary>How <c>AddClumsyVehicle</c> hosts one vehicle.</summary>
/// <remarks>Read once, when the host starts the vehicle.</remarks>
public sealed class ClumsyVehicleOptions
{
    /// <summary>
    /// Whether the vehicle's pilot becomes <see cref="ClumsyCore.PilotBase.Default"/> while the host runs,
    /// so movements given no pilot drive it. Default: false.
    /// </summary>
    public bool IsDefaultPilot { get; set; }

    /// <summary>
    /// How long the host's stop waits for the queue to give up its running action (after the drives
    /// were zeroed and the action's token cancelled) before it goes on; the host's own shutdown timeout
    /// bounds it as well. Default: 5 s. Range: 0 to 10 minutes.
    /// </summary>
    public TimeSpan QueueStopTimeout { get; set; } = TimeSpan.FromSeconds(5);
}
