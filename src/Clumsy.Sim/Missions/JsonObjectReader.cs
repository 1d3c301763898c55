using System.Globalization;
using System.Text.Json;
using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>
/// Reads one JSON object of a mission file strictly: it must be an object, every key must be one of
/// the known keys (checked first, so a misspelt key is reported as such, with the closest known key),
/// no key may appear twice, and every value must have the expected JSON type and be a finite number
/// where a number is expected. Every problem becomes a <see cref="MissionException"/> naming the
/// file, the row, the action and the field.
/// </summary>
internal sealed class JsonObjectReader
{
    /// <summary>The file, for errors.</summary>
    private readonly string _file;

    /// <summary>Where the object is (its field path is the object's own).</summary>
    private readonly MissionLocation _where;

    /// <summary>The object.</summary>
    private readonly JsonElement _object;

    /// <summary>Reads <paramref name="element"/>, which must be an object whose keys are all in <paramref name="known"/>.</summary>
    /// <param name="file">The file, for errors.</param>
    /// <param name="where">Where the object is.</param>
    /// <param name="element">The element.</param>
    /// <param name="what">What the object is, for errors ("a line action").</param>
    /// <param name="known">The keys allowed in it.</param>
    /// <exception cref="MissionException">Not an object, an unknown key, or a key given twice.</exception>
    public JsonObjectReader(string file, MissionLocation where, JsonElement element, string what, IReadOnlyCollection<string> known)
    {
        _file = file;
        _where = where;
        _object = element;
        if (element.ValueKind != JsonValueKind.Object)
        {
            throw Error(where, $"{what} must be a JSON object; it is {Describe(element)}");
        }

        if (StrictJson.CheckProperties(element, known) is [StrictJsonPropertyProblem p, ..])
        {
            string hint = p.Suggestion is null ? string.Empty : $"; did you mean '{p.Suggestion}'?";
            throw Error(where.Child(p.Name), p switch
            {
                { Unknown: true } => $"unknown field in {what} (known fields: {string.Join(", ", known)}){hint}",
                { Count: 2 } => $"the field is given twice in {what}",
                _ => Invariant($"the field is given {p.Count} times in {what}"),
            });
        }
    }

    /// <summary>Where the object is.</summary>
    public MissionLocation Where => _where;

    /// <summary>A required finite number.</summary>
    /// <param name="name">The key.</param>
    /// <returns>The value.</returns>
    public double Number(string name) => OptionalNumber(name) ?? throw Missing(name, "a number");

    /// <summary>An optional finite number.</summary>
    /// <param name="name">The key.</param>
    /// <returns>The value, or null when the key is absent.</returns>
    public double? OptionalNumber(string name)
    {
        if (!_object.TryGetProperty(name, out JsonElement e))
        {
            return null;
        }

        if (e.ValueKind != JsonValueKind.Number)
        {
            throw Error(_where.Child(name), $"must be a number; it is {Describe(e)}");
        }

        if (!e.TryGetDouble(out double v) || !double.IsFinite(v))
        {
            throw Error(_where.Child(name), $"{e.GetRawText()} is not a finite number");
        }

        return v;
    }

    /// <summary>A required number within [<paramref name="min"/>, <paramref name="max"/>].</summary>
    /// <param name="name">The key.</param>
    /// <param name="min">Smallest allowed.</param>
    /// <param name="max">Largest allowed.</param>
    /// <param name="unit">The unit, for the message.</param>
    /// <returns>The value.</returns>
    public double Number(string name, double min, double max, string unit) => OptionalNumber(name, min, max, unit) ?? throw Missing(name, "a number");

    /// <summary>An optional number within [<paramref name="min"/>, <paramref name="max"/>].</summary>
    /// <param name="name">The key.</param>
    /// <param name="min">Smallest allowed.</param>
    /// <param name="max">Largest allowed.</param>
    /// <param name="unit">The unit, for the message.</param>
    /// <returns>The value, or null when absent.</returns>
    public double? OptionalNumber(string name, double min, double max, string unit)
    {
        double? v = OptionalNumber(name);
        if (v is double d && !(d >= min && d <= max))
        {
            throw Error(_where.Child(name), Invariant($"{d} is out of range; it must be between {min} and {max} {unit}"));
        }

        return v;
    }

    /// <summary>An optional whole number within [<paramref name="min"/>, <paramref name="max"/>].</summary>
    /// <param name="name">The key.</param>
    /// <param name="min">Smallest allowed.</param>
    /// <param name="max">Largest allowed.</param>
    /// <returns>The value, or null when absent.</returns>
    public int? OptionalInteger(string name, int min, int max)
    {
        if (!_object.TryGetProperty(name, out JsonElement e))
        {
            return null;
        }

        if (e.ValueKind != JsonValueKind.Number)
        {
            throw Error(_where.Child(name), $"must be a whole number; it is {Describe(e)}");
        }

        if (!e.TryGetInt32(out int v) || v < min || v > max)
        {
            throw Error(_where.Child(name), Invariant($"{e.GetRawText()} is not a whole number between {min} and {max}"));
        }

        return v;
    }

    /// <summary>A required non-empty string.</summary>
    /// <param name="name">The key.</param>
    /// <returns>The value.</returns>
    public string String(string name) => OptionalString(name) ?? throw Missing(name, "a string");

    /// <summary>An optional non-empty string.</summary>
    /// <param name="name">The key.</param>
    /// <returns>The value, or null when absent.</returns>
    public string? OptionalString(string name)
    {
        if (!_object.TryGetProperty(name, out JsonElement e))
        {
            return null;
        }

        if (e.ValueKind != JsonValueKind.String)
        {
            throw Error(_where.Child(name), $"must be a string; it is {Describe(e)}");
        }

        string s = e.GetString()!;
        if (string.IsNullOrWhiteSpace(s))
        {
            throw Error(_where.Child(name), "must not be empty");
        }

        return s;
    }

    /// <summary>An optional boolean.</summary>
    /// <param name="name">The key.</param>
    /// <returns>The value, or null when absent.</returns>
    public bool? OptionalBool(string name)
    {
        if (!_object.TryGetProperty(name, out JsonElement e))
        {
            return null;
        }

        return e.ValueKind switch
        {
            JsonValueKind.True => true,
            JsonValueKind.False => false,
            _ => throw Error(_where.Child(name), $"must be true or false; it is {Describe(e)}"),
        };
    }

    /// <summary>An optional array.</summary>
    /// <param name="name">The key.</param>
    /// <returns>The array's elements, or null when absent.</returns>
    public IReadOnlyList<JsonElement>? OptionalArray(string name)
    {
        if (!_object.TryGetProperty(name, out JsonElement e))
        {
            return null;
        }

        if (e.ValueKind != JsonValueKind.Array)
        {
            throw Error(_where.Child(name), $"must be an array; it is {Describe(e)}");
        }

        return e.EnumerateArray().ToArray();
    }

    /// <summary>A required non-empty array.</summary>
    /// <param name="name">The key.</param>
    /// <param name="ofWhat">What its elements are, for the message.</param>
    /// <returns>The array's elements.</returns>
    public IReadOnlyList<JsonElement> NonEmptyArray(string name, string ofWhat)
    {
        IReadOnlyList<JsonElement> items = OptionalArray(name) ?? throw Missing(name, $"an array of {ofWhat}");
        if (items.Count == 0)
        {
            throw Error(_where.Child(name), $"is empty; give at least one of {ofWhat}");
        }

        return items;
    }

    /// <summary>An optional object, as the raw element (read it with a new reader).</summary>
    /// <param name="name">The key.</param>
    /// <returns>The element, or null when absent.</returns>
    public JsonElement? OptionalElement(string name) => _object.TryGetProperty(name, out JsonElement e) ? e : null;

    /// <summary>An error at <paramref name="where"/>.</summary>
    /// <param name="where">Where.</param>
    /// <param name="problem">What is wrong.</param>
    /// <param name="inner">The cause, if any.</param>
    /// <returns>The exception, to throw.</returns>
    public MissionException Error(MissionLocation where, string problem, Exception? inner = null) => new(_file, where, problem, inner);

    /// <summary>An error at field <paramref name="name"/> of this object.</summary>
    /// <param name="name">The key.</param>
    /// <param name="problem">What is wrong.</param>
    /// <returns>The exception, to throw.</returns>
    public MissionException FieldError(string name, string problem) => Error(_where.Child(name), problem);

    /// <summary>Describes a JSON value's kind for messages: "a string (\"fast\")".</summary>
    /// <param name="e">The value.</param>
    /// <returns>The description.</returns>
    public static string Describe(JsonElement e)
    {
        string raw = e.GetRawText();
        if (raw.Length > 40)
        {
            raw = string.Concat(raw.AsSpan(0, 37), "...");
        }

        return e.ValueKind switch
        {
            JsonValueKind.Object => "an object",
            JsonValueKind.Array => "an array",
            JsonValueKind.String => $"a string ({raw})",
            JsonValueKind.Number => $"a number ({raw})",
            JsonValueKind.True or JsonValueKind.False => $"a boolean ({raw})",
            JsonValueKind.Null => "null",
            _ => "nothing",
        };
    }

    private static string Invariant(FormattableString s) => s.ToString(CultureInfo.InvariantCulture);

    private MissionException Missing(string name, string what) => Error(_where.Child(name), $"required field is missing (it must be {what})");
}
