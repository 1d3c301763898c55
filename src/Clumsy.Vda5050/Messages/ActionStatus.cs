using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>Status of an action (§6.11). <c>PAUSED</c> is in the protocol text although the 2.1.0 state schema lacks it.</summary>
/// <remarks><b>Threads.</b> A value; any thread.</remarks>
[JsonConverter(typeof(JsonStringEnumConverter<ActionStatus>))]
public enum ActionStatus
{
    /// <summary>Received, waiting to be triggered.</summary>
    [JsonStringEnumMemberName("WAITING")]
    Waiting,

    /// <summary>Being prepared.</summary>
    [JsonStringEnumMemberName("INITIALIZING")]
    Initializing,

    /// <summary>Running.</summary>
    [JsonStringEnumMemberName("RUNNING")]
    Running,

    /// <summary>Paused.</summary>
    [JsonStringEnumMemberName("PAUSED")]
    Paused,

    /// <summary>Done.</summary>
    [JsonStringEnumMemberName("FINISHED")]
    Finished,

    /// <summary>Failed or cancelled.</summary>
    [JsonStringEnumMemberName("FAILED")]
    Failed,
}
