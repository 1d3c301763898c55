using System.Globalization;
using System.Text.Json;

namespace Clumsy.Sim.Fleet;

/// <summary>
/// The fleet command's <c>--map FILE</c>: the map's id and where each vehicle starts, in metres and
/// radians as VDA 5050 gives positions:
/// <code>{ "mapId": "hall1", "vehicles": [ { "serial": "sim1", "x": 0, "y": 0, "theta": 0 }, … ] }</code>
/// Every key is checked (unknown, duplicate, wrong type, not finite, out of ±1e6 m), every serial is
/// given once; a mistake is refused with the file, the place and what is wrong.
/// </summary>
/// <remarks><b>Threads.</b> Immutable once read.</remarks>
internal sealed class FleetMap
{
    /// <summary>The largest file read, bytes.</summary>
    public const int MaxBytes = 1 << 20;

    private FleetMap(string mapId, IReadOnlyList<FleetStart> starts)
    {
        MapId = mapId;
        Starts = starts;
    }

    /// <summary>The map every vehicle is on.</summary>
    public string MapId { get; }

    /// <summary>The start poses, in the file's order.</summary>
    public IReadOnlyList<FleetStart> Starts { get; }

    /// <summary>Reads and checks a map file.</summary>
    /// <param name="path">The file.</param>
    /// <returns>The map.</returns>
    /// <exception cref="FormatException">The file is missing, too large or wrong; the message names the file and the place.</exception>
    public static FleetMap Load(string path)
    {
        byte[] bytes;
        try
        {
            using FileStream f = File.OpenRead(path);
            bytes = new byte[MaxBytes + 1];
            int n = 0;
            int read;
            while (n < bytes.Length && (read = f.Read(bytes, n, bytes.Length - n)) > 0)
            {
                n += read;
            }

            if (n > MaxBytes)
            {
                throw new FormatException($"{path}: the map file is larger than {MaxBytes} bytes.");
            }

            Array.Resize(ref bytes, n);
        }
        catch (Exception e) when (e is IOException or UnauthorizedAccessException)
        {
            throw new FormatException($"{path}: the map file cannot be read: {e.Message}", e);
        }

        return Parse(path, bytes);
    }

    /// <summary>Parses a map file's content.</summary>
    /// <param name="file">The file's name, for messages.</param>
    /// <param name="utf8">The content.</param>
    /// <returns>The map.</returns>
    /// <exception cref="FormatException">The content is wrong; the message names the file and the place.</exception>
    public static FleetMap Parse(string file, ReadOnlySpan<byte> utf8)
    {
        JsonDocument doc;
        try
        {
            doc = JsonDocument.Parse(utf8.ToArray(), new JsonDocumentOptions { MaxDepth = 8, AllowDuplicateProperties = false });
        }
        catch (JsonException e)
        {
            throw new FormatException($"{file}: not valid JSON (line {(e.LineNumber ?? 0) + 1}, position {(e.BytePositionInLine ?? 0) + 1}): {e.Message}", e);
        }

        using (doc)
        {
            JsonElement root = doc.RootElement;
            Expect(file, "the file", root, JsonValueKind.Object);
            Keys(file, "the file", root, "mapId", "vehicles");
            string mapId = root.TryGetProperty("mapId", out JsonElement m) ? String(file, "mapId", m) : "map";
            if (!root.TryGetProperty("vehicles", out JsonElement list))
            {
                throw new FormatException($"{file}: 'vehicles' is missing (a list of {{ \"serial\", \"x\", \"y\", \"theta\" }}).");
            }

            Expect(file, "vehicles", list, JsonValueKind.Array);
            var starts = new List<FleetStart>();
            int i = 0;
            foreach (JsonElement v in list.EnumerateArray())
            {
                string at = string.Create(CultureInfo.InvariantCulture, $"vehicles[{i}]");
                Expect(file, at, v, JsonValueKind.Object);
                Keys(file, at, v, "serial", "x", "y", "theta");
                string serial = v.TryGetProperty("serial", out JsonElement s) ? String(file, at + ".serial", s) : throw new FormatException($"{file}: {at}.serial is missing.");
                if (starts.Any(x => x.Serial == serial))
                {
                    throw new FormatException($"{file}: {at}.serial '{serial}' is given twice.");
                }

                starts.Add(new FleetStart(serial, Number(file, at, v, "x", 1e6), Number(file, at, v, "y", 1e6), Number(file, at, v, "theta", 1000, optional: true)));
                i++;
            }

            if (starts.Count == 0)
            {
                throw new FormatException($"{file}: 'vehicles' is empty.");
            }

            return new FleetMap(mapId, starts);
        }
    }

    /// <summary>The start pose of a serial.</summary>
    /// <param name="serial">The vehicle.</param>
    /// <returns>Its start.</returns>
    /// <exception cref="FormatException">The map has none for it.</exception>
    public FleetStart StartOf(string serial) =>
        Starts.FirstOrDefault(s => s.Serial == serial) is { Serial: not null } start
            ? start
            : throw new FormatException($"the map has no start pose for vehicle '{serial}' (it has: {string.Join(", ", Starts.Select(s => s.Serial))}).");

    private static void Expect(string file, string at, JsonElement e, JsonValueKind kind)
    {
        if (e.ValueKind != kind)
        {
            throw new FormatException($"{file}: {at} must be a JSON {kind.ToString().ToLowerInvariant()}; it is {e.ValueKind.ToString().ToLowerInvariant()}.");
        }
    }

    private static void Keys(string file, string at, JsonElement o, params string[] known)
    {
        foreach (JsonProperty p in o.EnumerateObject())
        {
            if (!known.Contains(p.Name, StringComparer.Ordinal))
            {
                throw new FormatException($"{file}: {at} has an unknown key '{p.Name}' (known: {string.Join(", ", known)}).");
            }
        }
    }

    private static string String(string file, string at, JsonElement e)
    {
        if (e.ValueKind != JsonValueKind.String || string.IsNullOrWhiteSpace(e.GetString()))
        {
            throw new FormatException($"{file}: {at} must be a non-empty string.");
        }

        return e.GetString()!;
    }

    private static double Number(string file, string at, JsonElement o, string key, double limit, bool optional = false)
    {
        if (!o.TryGetProperty(key, out JsonElement e))
        {
            return optional ? 0 : throw new FormatException($"{file}: {at}.{key} is missing.");
        }

        if (e.ValueKind != JsonValueKind.Number || !e.TryGetDouble(out double d) || !double.IsFinite(d) || Math.Abs(d) > limit)
        {
            throw new FormatException(string.Create(CultureInfo.InvariantCulture, $"{file}: {at}.{key} must be a finite number within ±{limit}; it is {e.GetRawText()}."));
        }

        return d;
    }
}
