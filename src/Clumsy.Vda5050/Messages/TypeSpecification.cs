using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>Type of the AGV.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class TypeSpecification
{
    /// <summary>Series name.</summary>
    [JsonPropertyName("seriesName")]
    public string SeriesName { get; set; } = "";

    /// <summary>Series description.</summary>
    [JsonPropertyName("seriesDescription")]
    public string? SeriesDescription { get; set; }

    /// <summary>DIFF, OMNI or THREEWHEEL.</summary>
    [JsonPropertyName("agvKinematic")]
    public string AgvKinematic { get; set; } = "THREEWHEEL";

    /// <summary>FORKLIFT, CONVEYOR, TUGGER or CARRIER.</summary>
    [JsonPropertyName("agvClass")]
    public string AgvClass { get; set; } = "CARRIER";

    /// <summary>Maximum load mass, kg.</summary>
    [JsonPropertyName("maxLoadMass")]
    public double MaxLoadMass { get; set; }

    /// <summary>Localisation types, e.g. NATURAL, REFLECTOR.</summary>
    [JsonPropertyName("localizationTypes")]
    public IList<string> LocalizationTypes { get; set; } = [];

    /// <summary>Navigation types: PHYSICAL_LINE_GUIDED, VIRTUAL_LINE_GUIDED, AUTONOMOUS.</summary>
    [JsonPropertyName("navigationTypes")]
    public IList<string> NavigationTypes { get; set; } = [];
}
