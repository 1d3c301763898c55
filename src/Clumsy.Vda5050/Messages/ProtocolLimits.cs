using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>Limits of the protocol implementation.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class ProtocolLimits
{
    /// <summary>Maximum string lengths (none declared).</summary>
    [JsonPropertyName("maxStringLens")]
    public EmptyObject MaxStringLens { get; set; } = new();

    /// <summary>Maximum array lengths (none declared).</summary>
    [JsonPropertyName("maxArrayLens")]
    public EmptyObject MaxArrayLens { get; set; } = new();

    /// <summary>Timing.</summary>
    [JsonPropertyName("timing")]
    public Timing Timing { get; set; } = new();
}
