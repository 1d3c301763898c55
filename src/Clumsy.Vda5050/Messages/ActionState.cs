using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>The state of one action.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class ActionState
{
    /// <summary>The action's id.</summary>
    [JsonPropertyName("actionId")]
    public string ActionId { get; set; } = "";

    /// <summary>The action's type (informational).</summary>
    [JsonPropertyName("actionType")]
    public string? ActionType { get; set; }

    /// <summary>Additional information on the action.</summary>
    [JsonPropertyName("actionDescription")]
    public string? ActionDescription { get; set; }

    /// <summary>Where the action stands.</summary>
    [JsonPropertyName("actionStatus")]
    public ActionStatus ActionStatus { get; set; }

    /// <summary>What came of it.</summary>
    [JsonPropertyName("resultDescription")]
    public string? ResultDescription { get; set; }
}
