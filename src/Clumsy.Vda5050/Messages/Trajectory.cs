using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>A NURBS path (§6.6.6); control points in metres.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Trajectory
{
    /// <summary>Degree of the NURBS, at least 1.</summary>
    [JsonPropertyName("degree")]
    public double Degree { get; set; } = 1;

    /// <summary>Knot values in [0, 1]; as many as control points + degree + 1.</summary>
    [JsonPropertyName("knotVector")]
    public IList<double> KnotVector { get; set; } = [];

    /// <summary>Control points, start and end point included.</summary>
    [JsonPropertyName("controlPoints")]
    public IList<ControlPoint> ControlPoints { get; set; } = [];
}
