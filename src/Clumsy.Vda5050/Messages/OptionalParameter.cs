using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>An optional parameter and its support.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class OptionalParameter
{
    /// <summary>Full name, e.g. <c>order.nodes.nodePosition.allowedDeviationTheta</c>.</summary>
    [JsonPropertyName("parameter")]
    public string Parameter { get; set; } = "";

    /// <summary>SUPPORTED or REQUIRED.</summary>
    [JsonPropertyName("support")]
    public string Support { get; set; } = "SUPPORTED";
}
