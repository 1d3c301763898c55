using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>Level of an information.</summary>
/// <remarks><b>Threads.</b> A value; any thread.</remarks>
[JsonConverter(typeof(JsonStringEnumConverter<InfoLevel>))]
public enum InfoLevel
{
    /// <summary>For debugging.</summary>
    [JsonStringEnumMemberName("DEBUG")]
    Debug,

    /// <summary>For visualisation.</summary>
    [JsonStringEnumMemberName("INFO")]
    Info,
}
