namespace Clumsy.Dashboard;

/// <summary>A point of a trail.</summary>
/// <param name="Time">Seconds since the run's start.</param>
/// <param name="X">mm.</param>
/// <param name="Y">mm.</param>
internal readonly record struct TrailPoint(double Time, double X, double Y);
