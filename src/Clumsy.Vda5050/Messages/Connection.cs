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

/// <summary>State of the vehicle's connection to the broker.</summary>
/// <remarks><b>Threads.</b> A value; any thread.</remarks>
[JsonConverter(typeof(JsonStringEnumConverter<ConnectionState>))]
public enum ConnectionState
{
    /// <summary>Connected.</summary>
    [JsonStringEnumMemberName("ONLINE")]
    Online,

    /// <summary>Disconnected on purpose.</summary>
    [JsonStringEnumMemberName("OFFLINE")]
    Offline,

    /// <summary>Connection lost (the last will).</summary>
    [JsonStringEnumMemberName("CONNECTIONBROKEN")]
    ConnectionBroken,
}

/// <summary>The <c>visualization</c> message: the position and velocity, more often than the state.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe (see <see cref="Vda5050Message"/>).</remarks>
public sealed class Visualization : Vda5050Message
{
    /// <summary>Where the AGV is.</summary>
    [JsonPropertyName("agvPosition")]
    public AgvPosition? AgvPosition { get; set; }

    /// <summary>Its velocity in its own frame.</summary>
    [JsonPropertyName("velocity")]
    public Velocity? Velocity { get; set; }
}
