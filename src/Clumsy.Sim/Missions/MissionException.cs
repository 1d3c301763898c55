using System.Globalization;
using System.Text;

namespace Clumsy.Sim.Missions;

/// <summary>
/// A mission file was refused: it is missing, too large, not JSON, or a value in it is wrong. The
/// message names the file and, where they apply, the row (index and name), the action (index and
/// type) and the field, and says what is wrong; the same facts are in the properties.
/// </summary>
/// <remarks>
/// A mission is parsed, checked and every movement of it constructed before anything moves, so this
/// exception always comes before the first DriveTask and before any output file is written.
/// </remarks>
public sealed class MissionException : Exception
{
    /// <summary>Creates the exception with a message.</summary>
    public MissionException()
        : this("The mission was refused.")
    {
    }

    /// <summary>Creates the exception with a message.</summary>
    /// <param name="message">The message.</param>
    public MissionException(string message)
        : base(message)
    {
        File = string.Empty;
        Problem = message;
    }

    /// <summary>Creates the exception with a message and an inner exception.</summary>
    /// <param name="message">The message.</param>
    /// <param name="innerException">The cause.</param>
    public MissionException(string message, Exception? innerException)
        : base(message, innerException)
    {
        File = string.Empty;
        Problem = message;
    }

    /// <summary>Creates the exception for a problem at <paramref name="where"/> in <paramref name="file"/>.</summary>
    /// <param name="file">The mission file (a path, or the embedded default mission's name).</param>
    /// <param name="where">Where in the file the problem is.</param>
    /// <param name="problem">What is wrong, as a sentence without a final full stop.</param>
    /// <param name="innerException">The cause, if any.</param>
    internal MissionException(string file, MissionLocation where, string problem, Exception? innerException = null)
        : base(Describe(file, where, problem), innerException)
    {
        File = file;
        RowIndex = where.RowIndex;
        RowName = where.RowName;
        ActionIndex = where.ActionIndex;
        ActionType = where.ActionType;
        Field = where.Field;
        Line = where.Line;
        Position = where.Position;
        Problem = problem;
    }

    /// <summary>The mission file: a path, or the embedded default mission's name.</summary>
    public string File { get; }

    /// <summary>The row (0-based) the problem is in, or null.</summary>
    public int? RowIndex { get; }

    /// <summary>The row's name, when the row has one and it could be read.</summary>
    public string? RowName { get; }

    /// <summary>The action (0-based, within its row) the problem is in, or null.</summary>
    public int? ActionIndex { get; }

    /// <summary>The action's type (<c>line</c>, <c>steer</c>, …), when it could be read.</summary>
    public string? ActionType { get; }

    /// <summary>The field, as a path inside its row or action (for example <c>onObstacle.waitClear.distClear</c>), or null.</summary>
    public string? Field { get; }

    /// <summary>The line (1-based) of malformed JSON, or null.</summary>
    public long? Line { get; }

    /// <summary>The byte position in <see cref="Line"/> (1-based) of malformed JSON, or null.</summary>
    public long? Position { get; }

    /// <summary>What is wrong, without the location.</summary>
    public string Problem { get; }

    private static string Describe(string file, MissionLocation where, string problem)
    {
        var sb = new StringBuilder();
        sb.Append(CultureInfo.InvariantCulture, $"Mission '{file}'");
        if (where.Line is long line)
        {
            sb.Append(CultureInfo.InvariantCulture, $", line {line}");
            if (where.Position is long position)
            {
                sb.Append(CultureInfo.InvariantCulture, $", position {position}");
            }
        }

        if (where.RowIndex is int row)
        {
            sb.Append(CultureInfo.InvariantCulture, $", row {row}");
            if (!string.IsNullOrEmpty(where.RowName))
            {
                sb.Append(CultureInfo.InvariantCulture, $" '{where.RowName}'");
            }
        }

        if (where.ActionIndex is int action)
        {
            sb.Append(CultureInfo.InvariantCulture, $", action {action}");
            if (!string.IsNullOrEmpty(where.ActionType))
            {
                sb.Append(CultureInfo.InvariantCulture, $" ({where.ActionType})");
            }
        }

        if (!string.IsNullOrEmpty(where.Field))
        {
            sb.Append(CultureInfo.InvariantCulture, $", field '{where.Field}'");
        }

        sb.Append(": ").Append(problem).Append('.');
        return sb.ToString();
    }
}
