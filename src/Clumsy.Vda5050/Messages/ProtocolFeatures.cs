using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>Supported features.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class ProtocolFeatures
{
    /// <summary>Optional parameters supported or required.</summary>
    [JsonPropertyName("optionalParameters")]
    public IList<OptionalParameter> OptionalParameters { get; set; } = [];

    /// <summary>The actions the AGV can perform.</summary>
    [JsonPropertyName("agvActions")]
    public IList<AgvActionFeature> AgvActions { get; set; } = [];
}
