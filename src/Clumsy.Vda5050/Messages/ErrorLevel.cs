using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>Level of an error.</summary>
/// <remarks><b>Threads.</b> A value; any thread.</remarks>
[JsonConverter(typeof(JsonStringEnumConverter<ErrorLevel>))]
public enum ErrorLevel
{
    /// <summary>Self-resolving; the AGV is ready to start.</summary>
    [JsonStringEnumMemberName("WARNING")]
    Warning,

    /// <summary>The AGV is not in running condition; a human has to intervene.</summary>
    [JsonStringEnumMemberName("FATAL")]
    Fatal,
}
