using System.Text.Json.Serialization;

namespace Clumsy.Vda5050;

/// <summary>
/// The header every VDA 5050 message starts with (§6.4): <c>headerId</c>, <c>timestamp</c>,
/// <c>version</c>, <c>manufacturer</c>, <c>serialNumber</c>. It is not a JSON object of its own:
/// the fields sit at the top level of each message.
/// </summary>
/// <remarks>
/// <b>Threads.</b> Messages are plain data: not thread-safe. Build or read one on one thread, or
/// hand it over once (a message passed to a serializer must not change while it is written).
/// </remarks>
public abstract class Vda5050Message
{
    /// <summary>Header id: per topic, incremented by 1 with each sent message (uint32).</summary>
    [JsonPropertyName("headerId")]
    public long HeaderId { get; set; }

    /// <summary>When the message was made: ISO 8601, UTC, e.g. <c>2017-04-15T11:40:03.12Z</c>.</summary>
    [JsonPropertyName("timestamp")]
    public string Timestamp { get; set; } = "";

    /// <summary>The protocol version, [Major].[Minor].[Patch], e.g. <c>2.1.0</c>.</summary>
    [JsonPropertyName("version")]
    public string Version { get; set; } = "";

    /// <summary>Manufacturer of the AGV.</summary>
    [JsonPropertyName("manufacturer")]
    public string Manufacturer { get; set; } = "";

    /// <summary>Serial number of the AGV.</summary>
    [JsonPropertyName("serialNumber")]
    public string SerialNumber { get; set; } = "";
}
