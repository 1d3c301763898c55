using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>The <c>order</c> message (§6.6), master control to AGV: a graph of nodes and edges, base then horizon. Lengths in metres, angles in radians.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe (see <see cref="Vda5050Message"/>).</remarks>
public sealed class Order : Vda5050Message
{
    /// <summary>Order identification, shared by all updates of one order.</summary>
    [JsonPropertyName("orderId")]
    public string OrderId { get; set; } = "";

    /// <summary>Order update identification, unique per <see cref="OrderId"/> (uint32).</summary>
    [JsonPropertyName("orderUpdateId")]
    public long OrderUpdateId { get; set; }

    /// <summary>Zone set to use; optional.</summary>
    [JsonPropertyName("zoneSetId")]
    public string? ZoneSetId { get; set; }

    /// <summary>The nodes, in the order they are traversed.</summary>
    [JsonPropertyName("nodes")]
    public IList<Node> Nodes { get; set; } = [];

    /// <summary>The edges, in the order they are traversed; one fewer than <see cref="Nodes"/>.</summary>
    [JsonPropertyName("edges")]
    public IList<Edge> Edges { get; set; } = [];
}
