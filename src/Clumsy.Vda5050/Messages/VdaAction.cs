using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>An action of a node, an edge or an instantActions message (§6.8).</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class VdaAction
{
    /// <summary>The action's type, e.g. <c>pick</c>, <c>startPause</c>.</summary>
    [JsonPropertyName("actionType")]
    public string ActionType { get; set; } = "";

    /// <summary>Unique id of the action, matched by its <see cref="ActionState"/>.</summary>
    [JsonPropertyName("actionId")]
    public string ActionId { get; set; } = "";

    /// <summary>Additional information on the action.</summary>
    [JsonPropertyName("actionDescription")]
    public string? ActionDescription { get; set; }

    /// <summary>What else may happen while it runs.</summary>
    [JsonPropertyName("blockingType")]
    public BlockingType BlockingType { get; set; }

    /// <summary>Parameters of the action.</summary>
    [JsonPropertyName("actionParameters")]
    public IList<ActionParameter>? ActionParameters { get; set; }
}
