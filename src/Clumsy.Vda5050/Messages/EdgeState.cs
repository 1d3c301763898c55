using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>An edge still to traverse.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class EdgeState
{
    /// <summary>Edge identification.</summary>
    [JsonPropertyName("edgeId")]
    public string EdgeId { get; set; } = "";

    /// <summary>Its sequence id in the order.</summary>
    [JsonPropertyName("sequenceId")]
    public long SequenceId { get; set; }

    /// <summary>Additional information on the edge.</summary>
    [JsonPropertyName("edgeDescription")]
    public string? EdgeDescription { get; set; }

    /// <summary>True: base; false: horizon.</summary>
    [JsonPropertyName("released")]
    public bool Released { get; set; }

    /// <summary>The path the AGV takes (optional).</summary>
    [JsonPropertyName("trajectory")]
    public Trajectory? Trajectory { get; set; }
}
