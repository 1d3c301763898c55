using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>An error the AGV reports (§6.10.5).</summary>
/// <remarks><b>Threads.</b> Plain data, not thread-safe.</remarks>
public sealed class Vda5050Error
{
    /// <summary>Type of the error, e.g. <c>validationError</c>, <see cref="ErrorTypes"/>.</summary>
    [JsonPropertyName("errorType")]
    public string ErrorType { get; set; } = "";

    /// <summary>References that help to find the cause (headerId, topic, orderId, nodeId, …).</summary>
    [JsonPropertyName("errorReferences")]
    public IList<Reference> ErrorReferences { get; set; } = [];

    /// <summary>What went wrong, in words.</summary>
    [JsonPropertyName("errorDescription")]
    public string? ErrorDescription { get; set; }

    /// <summary>How to approach it.</summary>
    [JsonPropertyName("errorHint")]
    public string? ErrorHint { get; set; }

    /// <summary>WARNING: self-resolving; FATAL: needs a human.</summary>
    [JsonPropertyName("errorLevel")]
    public ErrorLevel ErrorLevel { get; set; }

    /// <summary>The value of the reference with this key, or null.</summary>
    /// <param name="key">A reference key, e.g. <c>orderId</c>.</param>
    /// <returns>Its value, or null when there is no such reference.</returns>
    public string? Ref(string key) => ErrorReferences.FirstOrDefault(r => r.ReferenceKey == key)?.ReferenceValue;
}
