namespace ClumsyCore;

/// <summary>A vehicle pose: position of the reference point (rear-axle centre) and heading.</summary>
/// <param name="X">mm.</param>
/// <param name="Y">mm.</param>
/// <param name="Heading">rad, counter-clockwise from the +X axis.</param>
/// <param name="Timestamp">When it was measured, on the pilot's clock.</param>
public readonly record struct Pose(double X, double Y, double Heading, long Timestamp)
{
    /// <summary>Whether all three coordinates are finite numbers.</summary>
    public bool IsFinite => double.IsFinite(X) && double.IsFinite(Y) && double.IsFinite(Heading);
}
