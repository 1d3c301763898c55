using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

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
