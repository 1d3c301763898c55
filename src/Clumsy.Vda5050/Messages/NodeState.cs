using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>A node still to traverse.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class NodeState
{
    /// <summary>Node identification.</summary>
    [JsonPropertyName("nodeId")]
    public string NodeId { get; set; } = "";

    /// <summary>Its sequence id in the order.</summary>
    [JsonPropertyName("sequenceId")]
    public long SequenceId { get; set; }

    /// <summary>Additional information on the node.</summary>
    [JsonPropertyName("nodeDescription")]
    public string? NodeDescription { get; set; }

    /// <summary>True: base; false: horizon.</summary>
    [JsonPropertyName("released")]
    public bool Released { get; set; }

    /// <summary>Where the node is (optional).</summary>
    [JsonPropertyName("nodePosition")]
    public NodeStatePosition? NodePosition { get; set; }
}
