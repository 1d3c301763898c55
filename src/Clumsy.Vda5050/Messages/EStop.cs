using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>Acknowledge type of an e-stop.</summary>
/// <remarks><b>Threads.</b> A value; any thread.</remarks>
[JsonConverter(typeof(JsonStringEnumConverter<EStop>))]
public enum EStop
{
    /// <summary>No e-stop active.</summary>
    [JsonStringEnumMemberName("NONE")]
    None,

    /// <summary>Auto-acknowledgeable (bumper, protective field).</summary>
    [JsonStringEnumMemberName("AUTOACK")]
    AutoAck,

    /// <summary>Acknowledged by hand at the vehicle.</summary>
    [JsonStringEnumMemberName("MANUAL")]
    Manual,

    /// <summary>Facility e-stop, acknowledged remotely.</summary>
    [JsonStringEnumMemberName("REMOTE")]
    Remote,
}
