using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>A key/value reference of an error or an information.</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Reference
{
    /// <summary>Creates an empty reference (for the serializer).</summary>
    public Reference()
    {
    }

    /// <summary>Creates a reference.</summary>
    /// <param name="key">The reference key.</param>
    /// <param name="value">The value.</param>
    public Reference(string key, string value)
    {
        ReferenceKey = key;
        ReferenceValue = value;
    }

    /// <summary>What is referenced, e.g. <c>nodeId</c>.</summary>
    [JsonPropertyName("referenceKey")]
    public string ReferenceKey { get; set; } = "";

    /// <summary>Its value.</summary>
    [JsonPropertyName("referenceValue")]
    public string ReferenceValue { get; set; } = "";
}
