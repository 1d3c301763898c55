using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>An action's blocking type (§6.6.6).</summary>
/// <remarks><b>Threads.</b> A value; any thread.</remarks>
[JsonConverter(typeof(JsonStringEnumConverter<BlockingType>))]
public enum BlockingType
{
    /// <summary>Allows driving and other actions.</summary>
    [JsonStringEnumMemberName("NONE")]
    None,

    /// <summary>Allows other actions but not driving.</summary>
    [JsonStringEnumMemberName("SOFT")]
    Soft,

    /// <summary>The only action allowed at that time.</summary>
    [JsonStringEnumMemberName("HARD")]
    Hard,
}
