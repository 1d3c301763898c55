namespace Clumsy.Sim.Fleet;

/// <summary>One vehicle's start pose on the fleet's map, in the protocol's units.</summary>
/// <param name="Serial">The vehicle's serial number.</param>
/// <param name="X">m.</param>
/// <param name="Y">m.</param>
/// <param name="Theta">rad, counter-clockwise from +x.</param>
internal readonly record struct FleetStart(string Serial, double X, double Y, double Theta);
