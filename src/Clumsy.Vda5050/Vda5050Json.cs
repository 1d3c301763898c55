using System.Globalization;
using System.Text;
using System.Text.Json;
using System.Text.Json.Nodes;
using Json.Schema;

namespace Clumsy.Vda5050;

/// <summary>
/// Reading and writing VDA 5050 messages with System.Text.Json (source-generated). Incoming
/// <c>order</c> and <c>instantActions</c> messages are checked against the embedded 2.1.0 schemas
/// before they are read, so a malformed message becomes a <c>validationError</c> that names the
/// message (headerId, topic and, where readable, orderId and orderUpdateId) rather than an exception.
/// </summary>
/// <remarks><b>Threads.</b> Every member may be called from any thread at the same time.</remarks>
public static class Vda5050Json
{
    /// <summary>The topic name of orders.</summary>
    public const string OrderTopic = "order";

    /// <summary>The topic name of instant actions.</summary>
    public const string InstantActionsTopic = "instantActions";

    /// <summary>How many schema errors a validationError's description lists at most.</summary>
    private const int MaxListedErrors = 5;

    /// <summary>Builds the schemas and runs one message of each incoming kind through the checks, once per process.</summary>
    private static readonly EvaluationOptions s_flag = new() { OutputFormat = OutputFormat.Flag };

    private static readonly Lazy<bool> s_prepared = new(PrepareOnce, LazyThreadSafetyMode.ExecutionAndPublication);

    /// <summary>Writes a message as JSON (nulls left out).</summary>
    /// <param name="message">The message.</param>
    /// <returns>UTF-8 JSON.</returns>
    /// <exception cref="NotSupportedException">The message is of a type this library does not define.</exception>
    public static byte[] SerializeToUtf8(Vda5050Message message)
    {
        ArgumentNullException.ThrowIfNull(message);
        return JsonSerializer.SerializeToUtf8Bytes(message, message.GetType(), Vda5050JsonContext.Default);
    }

    /// <summary>Writes a message as a JSON string (nulls left out).</summary>
    /// <param name="message">The message.</param>
    /// <returns>JSON.</returns>
    public static string Serialize(Vda5050Message message) => Encoding.UTF8.GetString(SerializeToUtf8(message));

    /// <summary>Reads a message without schema checks (for messages this library wrote itself, and tests).</summary>
    /// <typeparam name="T">The message type.</typeparam>
    /// <param name="json">JSON.</param>
    /// <returns>The message.</returns>
    /// <exception cref="JsonException">Not a valid message of that type.</exception>
    public static T Deserialize<T>(string json)
        where T : Vda5050Message
    {
        ArgumentNullException.ThrowIfNull(json);
        return (T)(JsonSerializer.Deserialize(json, typeof(T), Vda5050JsonContext.Default)
            ?? throw new JsonException("The message is JSON null."));
    }

    /// <summary>
    /// Makes the checks of incoming messages ready: builds the order and instantActions schemas and
    /// reads one small message of each through <see cref="ParseOrder"/> and
    /// <see cref="ParseInstantActions"/>, once per process (about 0.2 s on a small machine, most of it
    /// compiling the schema evaluator). Without it the first order a process receives waits for
    /// that, and every vehicle of the process that receives one meanwhile waits with it: 170 ms from
    /// order to state for each of 20 vehicles, measured. <see cref="Vda5050Vehicle"/> calls it
    /// when it is created, so a vehicle is ready before it goes ONLINE.
    /// </summary>
    /// <remarks><b>Threads.</b> Any thread; a second call returns at once (or waits for the first).</remarks>
    public static void Prepare() => _ = s_prepared.Value;

    private static bool PrepareOnce()
    {
        const string header = "\"headerId\":0,\"timestamp\":\"2026-01-01T00:00:00.000Z\",\"version\":\"2.1.0\",\"manufacturer\":\"m\",\"serialNumber\":\"s\"";
        ParseResult<Order> order = ParseOrder(Encoding.UTF8.GetBytes(
            "{" + header + ",\"orderId\":\"o\",\"orderUpdateId\":0,\"nodes\":[{\"nodeId\":\"a\",\"sequenceId\":0,\"released\":true,\"actions\":[]}],\"edges\":[]}"));
        ParseResult<InstantActions> instant = ParseInstantActions(Encoding.UTF8.GetBytes(
            "{" + header + ",\"actions\":[{\"actionId\":\"a\",\"actionType\":\"stateRequest\",\"blockingType\":\"NONE\"}]}"));
        return order.Message is not null && instant.Message is not null
            ? true
            : throw new InvalidOperationException($"The embedded VDA 5050 schemas refuse a valid message: {order.Error?.ErrorDescription ?? instant.Error?.ErrorDescription}");
    }

    /// <summary>Reads and checks an incoming order (§6.6.4.1: schema, JSON types).</summary>
    /// <param name="utf8Json">The payload.</param>
    /// <returns>The order, or the validationError to report.</returns>
    public static ParseResult<Order> ParseOrder(ReadOnlySpan<byte> utf8Json) => Parse<Order>(utf8Json, OrderTopic, legacyArray: null);

    /// <summary>Reads and checks an incoming instantActions message; the older key <c>instantActions</c> is read as <c>actions</c>.</summary>
    /// <param name="utf8Json">The payload.</param>
    /// <returns>The message, or the validationError to report.</returns>
    /// <remarks>2.0 masters (and 1.x habits) send the array under <c>instantActions</c>; 2.x names it <c>actions</c>.</remarks>
    public static ParseResult<InstantActions> ParseInstantActions(ReadOnlySpan<byte> utf8Json) =>
        Parse<InstantActions>(utf8Json, InstantActionsTopic, legacyArray: ("instantActions", "actions"));

    /// <summary>
    /// JSON that names a property twice is refused: which of the two a reader takes differs from
    /// reader to reader, so a master and the vehicle could read different orders from one message.
    /// </summary>
    private static readonly JsonDocumentOptions s_strict = new() { AllowDuplicateProperties = false };

    private static ParseResult<T> Parse<T>(ReadOnlySpan<byte> utf8Json, string topic, (string Old, string New)? legacyArray)
        where T : Vda5050Message
    {
        JsonDocument doc;
        try
        {
            doc = JsonDocument.Parse(utf8Json.ToArray(), s_strict);
        }
        catch (JsonException e)
        {
            return ParseResult<T>.Fail(Invalid(topic, utf8Json, $"The {topic} message is not valid JSON: {e.Message}"));
        }

        try
        {
            if (doc.RootElement.ValueKind != JsonValueKind.Object)
            {
                return ParseResult<T>.Fail(Invalid(topic, default(JsonElement), $"The {topic} message is not a JSON object."));
            }

            if (legacyArray is var (old, renamed) && !doc.RootElement.TryGetProperty(renamed, out _) && doc.RootElement.TryGetProperty(old, out _))
            {
                JsonObject o = JsonObject.Create(doc.RootElement)!;
                JsonNode? array = o[old];
                o.Remove(old);
                o[renamed] = array;
                JsonDocument renamedDoc = JsonDocument.Parse(o.ToJsonString()); // o still reads from doc: dispose that after
                doc.Dispose();
                doc = renamedDoc;
            }

            JsonElement root = doc.RootElement;

            // The flag alone first (it stops at the first failure); the list of what is wrong only for a message that fails.
            JsonSchema schema = Vda5050Schemas.Get(topic);
            if (!schema.Evaluate(root, s_flag).IsValid)
            {
                EvaluationResults results = schema.Evaluate(root, new EvaluationOptions { OutputFormat = OutputFormat.List });
                return ParseResult<T>.Fail(Invalid(topic, root, $"The {topic} message does not match the VDA 5050 2.1.0 schema: {Describe(results)}"));
            }

            try
            {
                T message = (T)(root.Deserialize(typeof(T), Vda5050JsonContext.Default)
                    ?? throw new JsonException("null"));
                return ParseResult<T>.Ok(message);
            }
            catch (JsonException e)
            {
                return ParseResult<T>.Fail(Invalid(topic, root, $"The {topic} message cannot be read: {e.Message}"));
            }
        }
        finally
        {
            doc.Dispose();
        }
    }

    /// <summary>A validationError for a message that is not strict JSON, naming it as far as a lenient read finds (a duplicated property, say).</summary>
    private static Vda5050Error Invalid(string topic, ReadOnlySpan<byte> utf8Json, string description)
    {
        try
        {
            using JsonDocument lenient = JsonDocument.Parse(utf8Json.ToArray());
            return Invalid(topic, lenient.RootElement, description);
        }
        catch (JsonException)
        {
            return Invalid(topic, default(JsonElement), description);
        }
    }

    /// <summary>A validationError (WARNING, §6.6.4.1) naming the message as far as it can be read.</summary>
    private static Vda5050Error Invalid(string topic, JsonElement message, string description)
    {
        var refs = new List<Reference> { new("topic", topic) };
        if (message.ValueKind == JsonValueKind.Object)
        {
            AddScalar(refs, message, "headerId");
            AddScalar(refs, message, "orderId");
            AddScalar(refs, message, "orderUpdateId");
        }

        return new Vda5050Error
        {
            ErrorType = ErrorTypes.ValidationError,
            ErrorLevel = ErrorLevel.Warning,
            ErrorReferences = refs,
            ErrorDescription = description,
        };
    }

    private static void AddScalar(List<Reference> refs, JsonElement message, string key)
    {
        if (message.TryGetProperty(key, out JsonElement v))
        {
            string? text = v.ValueKind switch
            {
                JsonValueKind.String => v.GetString(),
                JsonValueKind.Number => v.GetRawText(),
                _ => null,
            };
            if (text is not null)
            {
                refs.Add(new Reference(key, text));
            }
        }
    }

    private static string Describe(EvaluationResults results)
    {
        var lines = new List<string>();
        foreach (EvaluationResults d in results.Details ?? [])
        {
            if (d.Errors is null)
            {
                continue;
            }

            foreach (KeyValuePair<string, string> e in d.Errors)
            {
                lines.Add(string.Create(CultureInfo.InvariantCulture, $"{(d.InstanceLocation.ToString() is { Length: > 0 } p ? p : "/")}: {e.Value}"));
            }
        }

        int total = lines.Count;
        string listed = string.Join("; ", lines.Distinct().Take(MaxListedErrors));
        return total > MaxListedErrors ? $"{listed}; … ({total} errors)" : listed;
    }
}
