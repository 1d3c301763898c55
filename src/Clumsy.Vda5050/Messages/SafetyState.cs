using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>The safety state.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class SafetyState
{
    /// <summary>Acknowledge type of an active e-stop, or NONE.</summary>
    [JsonPropertyName("eStop")]
    public EStop EStop { get; set; }

    /// <summary>Whether a protective field is violated.</summary>
    [JsonPropertyName("fieldViolation")]
    public bool FieldViolation { get; set; }
}
