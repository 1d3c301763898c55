using System.Globalization;
using System.Text;
using System.Text.Json;
using System.Text.Unicode;

namespace ClumsyCore;

/// <summary>
/// The one strict JSON layer of the configuration and mission readers: a bounded file read (at most
/// <see cref="MaxBytes"/>, whatever length the file claims), a UTF-8 byte order mark skipped, text that must be
/// UTF-8, one pass of the reader for syntax (no comments, no trailing commas), nesting depth (at most
/// <see cref="MaxDepth"/>) and <c>\u</c> escapes of half a surrogate pair, each with line and position; then
/// the keys of each object: unknown keys (with the known key they are probably a misspelling of) and keys given
/// twice. Every refusal is a <see cref="StrictJsonException"/> or a <see cref="StrictJsonPropertyProblem"/>,
/// whose facts the readers put in their own errors.
/// </summary>
internal static class StrictJson
{
    /// <summary>The largest input accepted, in bytes: 1 MiB.</summary>
    public const int MaxBytes = 1024 * 1024;

    /// <summary>The deepest nesting of objects and arrays accepted.</summary>
    public const int MaxDepth = 16;

    /// <summary>The UTF-8 byte order mark EF BB BF. (Not "\xEF\xBB\xBF"u8: a C# string's \x escapes are UTF-16 characters.)</summary>
    private static ReadOnlySpan<byte> Utf8Bom => [0xEF, 0xBB, 0xBF];

    /// <summary>
    /// Reads the file at <paramref name="path"/>, but never more than <see cref="MaxBytes"/> + 1 bytes: its length
    /// is not trusted, since a device (<c>/dev/zero</c>), a FIFO or a file still being written has none or another.
    /// </summary>
    /// <param name="path">The file.</param>
    /// <param name="what">What the file should be, for the message about a directory: "a mission file".</param>
    /// <returns>The file's content.</returns>
    /// <exception cref="StrictJsonException">The file is missing, a directory, unreadable or larger than <see cref="MaxBytes"/>.</exception>
    public static byte[] ReadFile(string path, string what)
    {
        string directory = $"it is a directory, not a file; give the path of {what} (JSON)";
        if (Directory.Exists(path))
        {
            throw new StrictJsonException(directory);
        }

        try
        {
            using var stream = new FileStream(path, new FileStreamOptions
            {
                Mode = FileMode.Open,
                Access = FileAccess.Read,
                Share = FileShare.ReadWrite | FileShare.Delete,
                Options = FileOptions.SequentialScan,
                BufferSize = 0,
            });
            long declared = stream.CanSeek ? stream.Length : -1;
            if (declared > MaxBytes)
            {
                throw TooLarge("file", declared);
            }

            // One byte more than the limit, so that a file that grows (or a device without a length) is caught.
            byte[] buffer = new byte[Math.Max(declared + 1, 4096)];
            int total = 0;
            int read;
            while (total < buffer.Length && (read = stream.Read(buffer, total, buffer.Length - total)) > 0)
            {
                total += read;
                if (total == buffer.Length && buffer.Length <= MaxBytes)
                {
                    Array.Resize(ref buffer, Math.Min(buffer.Length * 2, MaxBytes + 1));
                }
            }

            return total <= MaxBytes
                ? buffer[..total]
                : throw new StrictJsonException(Invariant($"the file is larger than the limit of {MaxBytes} bytes (1 MiB); it was not read entirely"));
        }
        catch (FileNotFoundException ex)
        {
            throw new StrictJsonException("the file does not exist (not found)", innerException: ex);
        }
        catch (DirectoryNotFoundException ex)
        {
            throw new StrictJsonException("the file does not exist (its folder was not found)", innerException: ex);
        }
        catch (Exception ex) when (ex is IOException or UnauthorizedAccessException)
        {
            throw new StrictJsonException(Directory.Exists(path) ? directory : $"the file cannot be read ({ex.Message})", innerException: ex);
        }
    }

    /// <summary>Checks <paramref name="utf8"/> strictly and parses it.</summary>
    /// <param name="utf8">The input: UTF-8, with or without a byte order mark.</param>
    /// <param name="what">What the input is, for messages: "file" or "input".</param>
    /// <param name="expected">What the input should be, for the message about an empty one: "a JSON object with …".</param>
    /// <param name="checkStringValues">
    /// Whether string values, not only keys, must be free of half surrogate pairs; false where no value may be a string
    /// anyway, so that the reader reports the value's type against its key.
    /// </param>
    /// <returns>The document.</returns>
    /// <exception cref="StrictJsonException">The input is too large, not UTF-8, empty, malformed, too deep or holds half a surrogate pair.</exception>
    public static JsonDocument Parse(ReadOnlyMemory<byte> utf8, string what, string expected, bool checkStringValues = true)
    {
        if (utf8.Length > MaxBytes)
        {
            throw TooLarge(what, utf8.Length);
        }

        if (utf8.Span.StartsWith(Utf8Bom))
        {
            utf8 = utf8[Utf8Bom.Length..];
        }

        ReadOnlySpan<byte> bytes = utf8.Span;
        if (!Utf8.IsValid(bytes))
        {
            // Decoding stops at the first invalid byte; one char per byte is always room enough.
            _ = Utf8.ToUtf16(bytes, new char[bytes.Length], out int valid, out _, replaceInvalidSequences: false);
            (long line, long position) = At(bytes, valid);
            throw new StrictJsonException(Invariant($"the {what} is not valid UTF-8 (byte 0x{bytes[valid]:X2})"), hint: "save it as UTF-8", line: line, position: position);
        }

        if (bytes.Trim(" \t\r\n"u8).IsEmpty)
        {
            throw new StrictJsonException("malformed JSON", $"the {what} is empty", $"it must be {expected}");
        }

        Scan(bytes, checkStringValues);
        return JsonDocument.Parse(utf8, new JsonDocumentOptions { MaxDepth = MaxDepth + 1 });
    }

    /// <summary>The keys of <paramref name="obj"/> that are unknown or given more than once, in the order they first appear.</summary>
    /// <param name="obj">A JSON object.</param>
    /// <param name="known">The keys allowed in it (case-sensitive).</param>
    /// <returns>The problems; empty when every key is known and given once.</returns>
    public static IReadOnlyList<StrictJsonPropertyProblem> CheckProperties(JsonElement obj, IReadOnlyCollection<string> known) =>
    [
        .. from key in obj.EnumerateObject().GroupBy(p => p.Name, StringComparer.Ordinal) // in the order of first appearance
           let unknown = !known.Contains(key.Key)
           where unknown || key.Count() > 1
           select new StrictJsonPropertyProblem(key.Key, unknown, key.Count(), unknown ? Suggest(key.Key, known) : null),
    ];

    /// <summary>The known key nearest to <paramref name="name"/> by edit distance (case ignored), if it is near enough to be a typo.</summary>
    /// <param name="name">An unknown key.</param>
    /// <param name="known">The known keys.</param>
    /// <returns>The known key, or null.</returns>
    public static string? Suggest(string name, IEnumerable<string> known)
    {
        string? best = null;
        int bestDistance = int.MaxValue;
        foreach (string k in known)
        {
            int d = EditDistance(name.ToUpperInvariant(), k.ToUpperInvariant());
            if (d < bestDistance)
            {
                bestDistance = d;
                best = k;
            }
        }

        return bestDistance <= Math.Max(2, name.Length / 3) ? best : null;
    }

    private static StrictJsonException TooLarge(string what, long size) =>
        new(Invariant($"the {what} is {size} bytes ({size / (1024.0 * 1024.0):0.#} MiB), larger than the limit of {MaxBytes} bytes (1 MiB); it was not read"));

    /// <summary>
    /// One pass of the reader: malformed JSON, too deep nesting, and strings with a <c>\u</c> escape of half a
    /// surrogate pair, which cannot be read as text; with line and position.
    /// </summary>
    private static void Scan(ReadOnlySpan<byte> bytes, bool checkStringValues)
    {
        var reader = new Utf8JsonReader(bytes, new JsonReaderOptions { MaxDepth = 1024, CommentHandling = JsonCommentHandling.Disallow, AllowTrailingCommas = false });
        try
        {
            while (reader.Read())
            {
                if (reader.TokenType is JsonTokenType.StartObject or JsonTokenType.StartArray && reader.CurrentDepth >= MaxDepth)
                {
                    (long line, long position) = At(bytes, reader.TokenStartIndex);
                    throw new StrictJsonException("malformed JSON", Invariant($"objects and arrays are nested deeper than {MaxDepth} levels, the maximum depth"), line: line, position: position);
                }

                bool key = reader.TokenType == JsonTokenType.PropertyName;
                if ((key || (checkStringValues && reader.TokenType == JsonTokenType.String)) && reader.ValueIsEscaped && LoneSurrogate(reader.ValueSpan) is string escape)
                {
                    (long line, long position) = At(bytes, reader.TokenStartIndex);
                    throw new StrictJsonException(
                        $"a string contains {escape}, half of a surrogate pair without its other half",
                        "a \\uD800-\\uDBFF escape must be followed by a \\uDC00-\\uDFFF one",
                        key ? "a key cannot be decoded" : null,
                        line,
                        position);
                }
            }
        }
        catch (JsonException ex)
        {
            // The reader's message without its own (0-based) location, which the exception gives 1-based.
            string message = ex.Message;
            int at = message.IndexOf(" LineNumber:", StringComparison.Ordinal);
            string detail = (at > 0 ? message[..at] : message).TrimEnd(' ', '.', '|');
            throw new StrictJsonException("malformed JSON", detail, null, (ex.LineNumber ?? 0) + 1, (ex.BytePositionInLine ?? 0) + 1, ex);
        }
    }

    /// <summary>The line and position (1-based) of byte <paramref name="index"/>.</summary>
    private static (long Line, long Position) At(ReadOnlySpan<byte> bytes, long index)
    {
        ReadOnlySpan<byte> before = bytes[..(int)index];
        return (before.Count((byte)'\n') + 1, index - before.LastIndexOf((byte)'\n'));
    }

    /// <summary>The first <c>\uXXXX</c> escape in a string's raw (escaped) text that is half a surrogate pair without its other half, or null.</summary>
    private static string? LoneSurrogate(ReadOnlySpan<byte> raw)
    {
        for (int i = 0; i < raw.Length - 1; i++)
        {
            if (raw[i] != (byte)'\\')
            {
                continue;
            }

            if (raw[i + 1] != (byte)'u')
            {
                i++; // \\, \", \n, …: the escaped character does not start another escape
                continue;
            }

            char unit = Escaped(raw, i);
            if (!char.IsSurrogate(unit))
            {
                i += 5;
            }
            else if (char.IsHighSurrogate(unit) && i + 12 <= raw.Length && raw[i + 6] == (byte)'\\' && raw[i + 7] == (byte)'u' && char.IsLowSurrogate(Escaped(raw, i + 6)))
            {
                i += 11; // a whole pair
            }
            else
            {
                return Encoding.ASCII.GetString(raw.Slice(i, 6));
            }
        }

        return null;
    }

    /// <summary>The UTF-16 unit of the <c>\uXXXX</c> escape at <paramref name="at"/> (the reader has checked that four hex digits follow).</summary>
    private static char Escaped(ReadOnlySpan<byte> raw, int at) =>
        (char)int.Parse(raw.Slice(at + 2, 4), NumberStyles.AllowHexSpecifier, CultureInfo.InvariantCulture);

    private static int EditDistance(string a, string b)
    {
        int[] row = new int[b.Length + 1];
        for (int j = 0; j <= b.Length; j++)
        {
            row[j] = j;
        }

        for (int i = 1; i <= a.Length; i++)
        {
            int diagonal = row[0];
            row[0] = i;
            for (int j = 1; j <= b.Length; j++)
            {
                int above = row[j];
                row[j] = Math.Min(Math.Min(row[j] + 1, row[j - 1] + 1), diagonal + (a[i - 1] == b[j - 1] ? 0 : 1));
                diagonal = above;
            }
        }

        return row[b.Length];
    }

    private static string Invariant(FormattableString s) => s.ToString(CultureInfo.InvariantCulture);
}
