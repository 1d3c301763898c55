using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>The <c>connection</c> message (§6.14): ONLINE, OFFLINE, or CONNECTIONBROKEN (the last will).</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe (see <see cref="Vda5050Message"/>).</remarks>
public sealed class Connection : Vda5050Message
{
    /// <summary>The connection's state.</summary>
    [JsonPropertyName("connectionState")]
    public ConnectionState ConnectionState { get; set; }
}
