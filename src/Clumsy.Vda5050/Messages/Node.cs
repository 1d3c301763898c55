using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>A node of an order.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Node
{
    /// <summary>Node identification.</summary>
    [JsonPropertyName("nodeId")]
    public string NodeId { get; set; } = "";

    /// <summary>Position in the order's sequence: even for nodes (0, 2, 4, …).</summary>
    [JsonPropertyName("sequenceId")]
    public long SequenceId { get; set; }

    /// <summary>Additional information on the node.</summary>
    [JsonPropertyName("nodeDescription")]
    public string? NodeDescription { get; set; }

    /// <summary>True: part of the base; false: part of the horizon.</summary>
    [JsonPropertyName("released")]
    public bool Released { get; set; }

    /// <summary>Where the node is; optional in the protocol, required by a Clumsy vehicle.</summary>
    [JsonPropertyName("nodePosition")]
    public NodePosition? NodePosition { get; set; }

    /// <summary>Actions to execute on the node; empty when none.</summary>
    [JsonPropertyName("actions")]
    public IList<VdaAction> Actions { get; set; } = [];
}
