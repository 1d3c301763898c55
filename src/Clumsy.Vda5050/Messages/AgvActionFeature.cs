using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>An action the AGV can perform, and where.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class AgvActionFeature
{
    /// <summary>The action type.</summary>
    [JsonPropertyName("actionType")]
    public string ActionType { get; set; } = "";

    /// <summary>INSTANT, NODE, EDGE.</summary>
    [JsonPropertyName("actionScopes")]
    public IList<string> ActionScopes { get; set; } = [];
}
