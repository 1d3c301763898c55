using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>The battery.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class BatteryState
{
    /// <summary>State of charge, %.</summary>
    [JsonPropertyName("batteryCharge")]
    public double BatteryCharge { get; set; }

    /// <summary>Voltage, V.</summary>
    [JsonPropertyName("batteryVoltage")]
    public double? BatteryVoltage { get; set; }

    /// <summary>Health, % (0 – 100).</summary>
    [JsonPropertyName("batteryHealth")]
    public int? BatteryHealth { get; set; }

    /// <summary>Whether it is charging.</summary>
    [JsonPropertyName("charging")]
    public bool Charging { get; set; }

    /// <summary>Estimated reach, m.</summary>
    [JsonPropertyName("reach")]
    public long? Reach { get; set; }
}
