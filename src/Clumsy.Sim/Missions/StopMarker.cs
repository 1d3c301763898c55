namespace Clumsy.Sim.Missions;

/// <summary>A place where the vehicle was stopped.</summary>
/// <param name="TimeNs">When, ns since the mission start.</param>
/// <param name="Row">The row.</param>
/// <param name="Action">The action.</param>
/// <param name="Kind">What stopped it.</param>
/// <param name="Label">A short label.</param>
/// <param name="X">True X, mm.</param>
/// <param name="Y">True Y, mm.</param>
/// <param name="Heading">True heading, rad.</param>
internal readonly record struct StopMarker(long TimeNs, int Row, int Action, StopKind Kind, string Label, double X, double Y, double Heading);
