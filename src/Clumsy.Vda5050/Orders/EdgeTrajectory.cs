using System.Globalization;
using ClumsyCore;

namespace Clumsy.Vda5050;

/// <summary>An edge's NURBS <c>trajectory</c> (§6.6.6) as the path the vehicle follows, in millimetres.</summary>
/// <remarks><b>Threads.</b> Stateless; any thread.</remarks>
internal static class EdgeTrajectory
{
    /// <summary>The path of a trajectory: one NURBS segment, degree 1 to 3, control points converted from metres.</summary>
    /// <param name="trajectory">The edge's trajectory.</param>
    /// <returns>The path.</returns>
    /// <exception cref="ArgumentException">The trajectory cannot be followed; the message says why, in the protocol's terms.</exception>
    public static AgvPath ToPath(Trajectory trajectory)
    {
        ArgumentNullException.ThrowIfNull(trajectory);
        double degree = trajectory.Degree;
        if (!(degree is >= 1 and <= 3) || degree != Math.Floor(degree))
        {
            throw new ArgumentException(string.Create(CultureInfo.InvariantCulture, $"its degree is {degree}; this vehicle follows NURBS of degree 1, 2 or 3"));
        }

        var points = new List<(double X, double Y, double Weight)>(trajectory.ControlPoints.Count);
        foreach (ControlPoint c in trajectory.ControlPoints)
        {
            points.Add((Units.ToMillimetres(c.X), Units.ToMillimetres(c.Y), c.Weight ?? 1));
        }

        return new AgvPath(PathSegment.Nurbs((int)degree, points, [.. trajectory.KnotVector]));
    }

    /// <summary>A deep copy (for a state's <c>edgeStates</c>, which are the handler's own), or null.</summary>
    /// <param name="trajectory">The order's trajectory, or null.</param>
    /// <returns>The copy.</returns>
    public static Trajectory? Copy(Trajectory? trajectory) => trajectory is null ? null : new Trajectory
    {
        Degree = trajectory.Degree,
        KnotVector = [.. trajectory.KnotVector],
        ControlPoints = [.. trajectory.ControlPoints.Select(c => new ControlPoint { X = c.X, Y = c.Y, Weight = c.Weight })],
    };
}
