using System.Globalization;
using System.Text;

namespace ClumsyCore;

/// <summary>
/// A JSON input refused by <see cref="StrictJson"/>: the file cannot be read or is too large, or the text is not
/// UTF-8, not JSON, too deeply nested or holds half a surrogate pair. The facts are in the properties, so that each
/// reader puts them in its own error (a configuration problem, a mission error with its location) without parsing
/// <see cref="Exception.Message"/>.
/// </summary>
internal sealed class StrictJsonException : Exception
{
    /// <summary>Creates the exception.</summary>
    /// <param name="problem">What is wrong, without a final full stop ("malformed JSON").</param>
    /// <param name="detail">More about it, or null ("'o' is an invalid end of a number").</param>
    /// <param name="hint">What to do, or null ("save it as UTF-8").</param>
    /// <param name="line">The 1-based line, or null when the problem concerns the whole input.</param>
    /// <param name="position">The 1-based byte position in <paramref name="line"/>, or null.</param>
    /// <param name="innerException">The cause, if any.</param>
    public StrictJsonException(string problem, string? detail = null, string? hint = null, long? line = null, long? position = null, Exception? innerException = null)
        : base(Describe(problem, detail, hint, line, position, inlineLocation: true), innerException)
    {
        Problem = problem;
        Detail = detail;
        Hint = hint;
        Line = line;
        Position = position;
    }

    /// <summary>What is wrong, without location or full stop.</summary>
    public string Problem { get; }

    /// <summary>More about it, or null.</summary>
    public string? Detail { get; }

    /// <summary>What to do about it, or null.</summary>
    public string? Hint { get; }

    /// <summary>The 1-based line, or null when the problem concerns the whole input.</summary>
    public long? Line { get; }

    /// <summary>The 1-based byte position in <see cref="Line"/>, or null.</summary>
    public long? Position { get; }

    /// <summary>The problem as one clause without a final full stop: "malformed JSON at line 3, position 5: …".</summary>
    /// <param name="inlineLocation">Whether to say the line and position (false when the caller shows them itself).</param>
    /// <returns>The text.</returns>
    public string Describe(bool inlineLocation) => Describe(Problem, Detail, Hint, Line, Position, inlineLocation);

    private static string Describe(string problem, string? detail, string? hint, long? line, long? position, bool inlineLocation)
    {
        var sb = new StringBuilder(problem);
        if (inlineLocation && line is long l)
        {
            sb.Append(CultureInfo.InvariantCulture, $" at line {l}, position {position}");
        }

        if (detail is not null)
        {
            sb.Append(": ").Append(detail);
        }

        if (hint is not null)
        {
            sb.Append("; ").Append(hint);
        }

        return sb.ToString();
    }
}
