using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>
/// The <c>factsheet</c> message (§6.15): what the AGV is and what it can do. Clumsy fills the
/// parts the schema requires and the actions it supports; geometry and load specification stay
/// empty objects.
/// </summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe (see <see cref="Vda5050Message"/>).</remarks>
public sealed class Factsheet : Vda5050Message
{
    /// <summary>Type of the AGV.</summary>
    [JsonPropertyName("typeSpecification")]
    public TypeSpecification TypeSpecification { get; set; } = new();

    /// <summary>Physical limits, m, m/s, m/s².</summary>
    [JsonPropertyName("physicalParameters")]
    public PhysicalParameters PhysicalParameters { get; set; } = new();

    /// <summary>Limits of the protocol implementation.</summary>
    [JsonPropertyName("protocolLimits")]
    public ProtocolLimits ProtocolLimits { get; set; } = new();

    /// <summary>Optional parameters and actions supported.</summary>
    [JsonPropertyName("protocolFeatures")]
    public ProtocolFeatures ProtocolFeatures { get; set; } = new();

    /// <summary>Geometry (not described by Clumsy yet: an empty object).</summary>
    [JsonPropertyName("agvGeometry")]
    public EmptyObject AgvGeometry { get; set; } = new();

    /// <summary>Load specification (not described by Clumsy yet: an empty object).</summary>
    [JsonPropertyName("loadSpecification")]
    public EmptyObject LoadSpecification { get; set; } = new();
}

/// <summary>A JSON object with no members.</summary>
/// <remarks><b>Threads.</b> Immutable; any thread.</remarks>
public sealed class EmptyObject
{
}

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

/// <summary>Physical limits.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class PhysicalParameters
{
    /// <summary>Minimal controlled continuous speed, m/s.</summary>
    [JsonPropertyName("speedMin")]
    public double SpeedMin { get; set; }

    /// <summary>Maximum speed, m/s.</summary>
    [JsonPropertyName("speedMax")]
    public double SpeedMax { get; set; }

    /// <summary>Maximum acceleration, m/s².</summary>
    [JsonPropertyName("accelerationMax")]
    public double AccelerationMax { get; set; }

    /// <summary>Maximum deceleration, m/s².</summary>
    [JsonPropertyName("decelerationMax")]
    public double DecelerationMax { get; set; }

    /// <summary>Maximum height, m.</summary>
    [JsonPropertyName("heightMax")]
    public double HeightMax { get; set; }

    /// <summary>Width, m.</summary>
    [JsonPropertyName("width")]
    public double Width { get; set; }

    /// <summary>Length, m.</summary>
    [JsonPropertyName("length")]
    public double Length { get; set; }
}

/// <summary>Limits of the protocol implementation.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class ProtocolLimits
{
    /// <summary>Maximum string lengths (none declared).</summary>
    [JsonPropertyName("maxStringLens")]
    public EmptyObject MaxStringLens { get; set; } = new();

    /// <summary>Maximum array lengths (none declared).</summary>
    [JsonPropertyName("maxArrayLens")]
    public EmptyObject MaxArrayLens { get; set; } = new();

    /// <summary>Timing.</summary>
    [JsonPropertyName("timing")]
    public Timing Timing { get; set; } = new();
}

/// <summary>Timing limits, s.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Timing
{
    /// <summary>Minimum interval between orders, s.</summary>
    [JsonPropertyName("minOrderInterval")]
    public double MinOrderInterval { get; set; }

    /// <summary>Minimum interval between states, s.</summary>
    [JsonPropertyName("minStateInterval")]
    public double MinStateInterval { get; set; }

    /// <summary>Default interval between states, s.</summary>
    [JsonPropertyName("defaultStateInterval")]
    public double? DefaultStateInterval { get; set; }

    /// <summary>Default interval between visualization messages, s.</summary>
    [JsonPropertyName("visualizationInterval")]
    public double? VisualizationInterval { get; set; }
}

/// <summary>Supported features.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class ProtocolFeatures
{
    /// <summary>Optional parameters supported or required.</summary>
    [JsonPropertyName("optionalParameters")]
    public IList<OptionalParameter> OptionalParameters { get; set; } = [];

    /// <summary>The actions the AGV can perform.</summary>
    [JsonPropertyName("agvActions")]
    public IList<AgvActionFeature> AgvActions { get; set; } = [];
}

/// <summary>An optional parameter and its support.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class OptionalParameter
{
    /// <summary>Full name, e.g. <c>order.nodes.nodePosition.allowedDeviationTheta</c>.</summary>
    [JsonPropertyName("parameter")]
    public string Parameter { get; set; } = "";

    /// <summary>SUPPORTED or REQUIRED.</summary>
    [JsonPropertyName("support")]
    public string Support { get; set; } = "SUPPORTED";
}

/// <summary>An action the AGV can perform, and where.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class AgvActionFeature
{
    /// <summary>The action type.</summary>
    [JsonPropertyName("actionType")]
    public string ActionType { get; set; } = "";

    /// <summary>INSTANT, NODE, EDGE.</summary>
    [JsonPropertyName("actionScopes")]
    public IList<string> ActionScopes { get; set; } = [];
}
