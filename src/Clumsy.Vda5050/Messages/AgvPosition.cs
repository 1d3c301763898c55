using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>The AGV's position on a map, m and rad.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class AgvPosition
{
    /// <summary>X, m.</summary>
    [JsonPropertyName("x")]
    public double X { get; set; }

    /// <summary>Y, m.</summary>
    [JsonPropertyName("y")]
    public double Y { get; set; }

    /// <summary>Orientation, rad in [−π, π].</summary>
    [JsonPropertyName("theta")]
    public double Theta { get; set; }

    /// <summary>The map the position is on.</summary>
    [JsonPropertyName("mapId")]
    public string MapId { get; set; } = "";

    /// <summary>Additional information on the map.</summary>
    [JsonPropertyName("mapDescription")]
    public string? MapDescription { get; set; }

    /// <summary>Whether the position is initialised.</summary>
    [JsonPropertyName("positionInitialized")]
    public bool PositionInitialized { get; set; }

    /// <summary>Quality of the localisation, 0 – 1.</summary>
    [JsonPropertyName("localizationScore")]
    public double? LocalizationScore { get; set; }

    /// <summary>Deviation range of the position, m.</summary>
    [JsonPropertyName("deviationRange")]
    public double? DeviationRange { get; set; }
}
