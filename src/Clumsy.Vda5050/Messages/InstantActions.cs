using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>
/// The <c>instantActions</c> message (§6.9): actions to perform at once, outside the order. Read
/// under the 2.x key <c>actions</c> and under the older key <c>instantActions</c> that some 2.0
/// masters still send (<see cref="Vda5050Json.ParseInstantActions"/> accepts both); always written
/// as <c>actions</c>.
/// </summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe (see <see cref="Vda5050Message"/>).</remarks>
public sealed class InstantActions : Vda5050Message
{
    /// <summary>The actions, in the order they are to be performed.</summary>
    [JsonPropertyName("actions")]
    public IList<VdaAction> Actions { get; set; } = [];
}
