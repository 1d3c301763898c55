using System.Collections.ObjectModel;
using System.Text;

namespace ClumsyCore;

/// <summary>
/// Thrown when a configuration (a file passed to <see cref="Configuration.FromFile(string)"/> or a string
/// passed to <see cref="Configuration.Parse(string, string)"/>) is refused.
/// </summary>
/// <remarks>
/// <para>
/// One exception lists every problem found, so that a file can be fixed in one pass. The
/// <see cref="Exception.Message"/> names the file, and for each problem the key, the value found and the
/// allowed range, for example:
/// </para>
/// <code>
/// Configuration file '/etc/agv/clumsy.json' was refused; the configuration in force is unchanged:
///   - DriveTaskInterval: 0 is out of range; allowed 1–1000 ms (integer).
/// </code>
/// <para>
/// When this exception is thrown, <see cref="Configuration.conf"/> has not been changed.
/// </para>
/// </remarks>
public sealed class ConfigurationException : Exception
{
    /// <summary>
    /// Initializes a new instance with a generic message, no <see cref="FilePath"/> and no <see cref="Problems"/>.
    /// </summary>
    public ConfigurationException()
        : this("The configuration was refused.")
    {
    }

    /// <summary>
    /// Initializes a new instance with the given message, no <see cref="FilePath"/> and no <see cref="Problems"/>.
    /// </summary>
    /// <param name="message">The message that describes the error.</param>
    public ConfigurationException(string message)
        : base(message)
    {
        Problems = ReadOnlyCollection<ConfigurationProblem>.Empty;
    }

    /// <summary>
    /// Initializes a new instance with the given message and inner exception, no <see cref="FilePath"/> and no
    /// <see cref="Problems"/>.
    /// </summary>
    /// <param name="message">The message that describes the error.</param>
    /// <param name="innerException">The exception that caused this one, or <see langword="null"/>.</param>
    public ConfigurationException(string message, Exception? innerException)
        : base(message, innerException)
    {
        Problems = ReadOnlyCollection<ConfigurationProblem>.Empty;
    }

    /// <summary>
    /// Initializes a new instance describing a refused configuration; the message is built from the problems.
    /// </summary>
    /// <param name="filePath">The file that was refused, or <see langword="null"/> when the input was not a file.</param>
    /// <param name="sourceName">What to call the input in the message when <paramref name="filePath"/> is <see langword="null"/>.</param>
    /// <param name="problems">Every problem found; at least one.</param>
    /// <param name="innerException">The exception that caused the refusal, if any.</param>
    internal ConfigurationException(
        string? filePath,
        string sourceName,
        IReadOnlyList<ConfigurationProblem> problems,
        Exception? innerException = null)
        : base(FormatMessage(filePath, sourceName, problems), innerException)
    {
        FilePath = filePath;
        Problems = new ReadOnlyCollection<ConfigurationProblem>([.. problems]);
    }

    /// <summary>
    /// Gets the path of the configuration file that was refused, exactly as it was passed to
    /// <see cref="Configuration.FromFile(string)"/>; <see langword="null"/> when the input was not a file
    /// (for example <see cref="Configuration.Parse(string, string)"/>).
    /// </summary>
    public string? FilePath { get; }

    /// <summary>
    /// Gets every problem found, in the order found. Empty when the exception was created with one of the
    /// general-purpose constructors.
    /// </summary>
    public IReadOnlyList<ConfigurationProblem> Problems { get; }

    private static string FormatMessage(string? filePath, string sourceName, IReadOnlyList<ConfigurationProblem> problems)
    {
        ArgumentNullException.ThrowIfNull(problems);
        var sb = new StringBuilder();
        if (filePath is not null)
        {
            sb.Append("Configuration file '").Append(filePath)
              .Append("' was refused; the configuration in force is unchanged:");
        }
        else
        {
            sb.Append("Configuration '").Append(sourceName).Append("' was refused:");
        }

        foreach (ConfigurationProblem p in problems)
        {
            sb.Append('\n').Append("  - ");
            if (p.Key.Length > 0)
            {
                AppendPrintable(sb, p.Key).Append(": ");
            }

            sb.Append(p.Message);
        }

        return sb.ToString();
    }

    // Keys come from untrusted input; keep the one-problem-per-line layout intact.
    private static StringBuilder AppendPrintable(StringBuilder sb, string text)
    {
        foreach (char c in text)
        {
            if (char.IsControl(c))
            {
                sb.Append("\\u").Append(((int)c).ToString("x4", System.Globalization.CultureInfo.InvariantCulture));
            }
            else
            {
                sb.Append(c);
            }
        }

        return sb;
    }
}
