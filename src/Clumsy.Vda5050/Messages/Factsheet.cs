using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>
/// The <c>factsheet</c> message (§6.15): what the AGV is and what it can do. Clumsy fills the
/// parts the schema requires and the actions it supports; geometry and load specification stay
/// empty objects.
/// </summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe (see <see cref="Vda5050Message"/>).</remarks>
public sealed class Factsheet : Vda5050Message
{
    /// <summary>Type of the AGV.</summary>
    [JsonPropertyName("typeSpecification")]
    public TypeSpecification TypeSpecification { get; set; } = new();

    /// <summary>Physical limits, m, m/s, m/s².</summary>
    [JsonPropertyName("physicalParameters")]
    public PhysicalParameters PhysicalParameters { get; set; } = new();

    /// <summary>Limits of the protocol implementation.</summary>
    [JsonPropertyName("protocolLimits")]
    public ProtocolLimits ProtocolLimits { get; set; } = new();

    /// <summary>Optional parameters and actions supported.</summary>
    [JsonPropertyName("protocolFeatures")]
    public ProtocolFeatures ProtocolFeatures { get; set; } = new();

    /// <summary>Geometry (not described by Clumsy yet: an empty object).</summary>
    [JsonPropertyName("agvGeometry")]
    public EmptyObject AgvGeometry { get; set; } = new();

    /// <summary>Load specification (not described by Clumsy yet: an empty object).</summary>
    [JsonPropertyName("loadSpecification")]
    public EmptyObject LoadSpecification { get; set; } = new();
}
