namespace Clumsy.Vda5050;

/// <summary>The vehicle's pose as the protocol sees it: metres and radians on a map.</summary>
/// <param name="X">m.</param>
/// <param name="Y">m.</param>
/// <param name="Theta">rad.</param>
/// <param name="MapId">The map.</param>
/// <remarks><b>Threads.</b> Immutable; any thread.</remarks>
public readonly record struct VehiclePose(double X, double Y, double Theta, string MapId);
