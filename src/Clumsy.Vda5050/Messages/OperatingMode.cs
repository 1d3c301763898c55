using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>Who controls the AGV (§6.10.6, operating modes).</summary>
/// <remarks><b>Threads.</b> A value; any thread.</remarks>
[JsonConverter(typeof(JsonStringEnumConverter<OperatingMode>))]
public enum OperatingMode
{
    /// <summary>Under full control of the master control.</summary>
    [JsonStringEnumMemberName("AUTOMATIC")]
    Automatic,

    /// <summary>Master control, speed from the HMI.</summary>
    [JsonStringEnumMemberName("SEMIAUTOMATIC")]
    Semiautomatic,

    /// <summary>Driven by hand.</summary>
    [JsonStringEnumMemberName("MANUAL")]
    Manual,

    /// <summary>Service mode.</summary>
    [JsonStringEnumMemberName("SERVICE")]
    Service,

    /// <summary>Being taught.</summary>
    [JsonStringEnumMemberName("TEACHIN")]
    Teachin,
}
