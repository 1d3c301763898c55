using System.Text.Json;
using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>One parameter of an action: a key and a value of any JSON type.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class ActionParameter
{
    /// <summary>The key, e.g. <c>duration</c>.</summary>
    [JsonPropertyName("key")]
    public string Key { get; set; } = "";

    /// <summary>The value: array, boolean, number, string or object.</summary>
    [JsonPropertyName("value")]
    public JsonElement Value { get; set; }
}
