using System.Text.RegularExpressions;

namespace Clumsy.Packaging.Tests;

/// <summary>The parts of README.md that the tests run: a section's fenced code blocks.</summary>
internal static partial class Readme
{
    /// <summary>The text of the <c>## </c> section headed <paramref name="heading"/>, up to the next <c>## </c> heading.</summary>
    public static string Section(string markdown, string heading)
    {
        string[] lines = markdown.ReplaceLineEndings("\n").Split('\n');
        int start = Array.FindIndex(lines, l => l.TrimEnd() == "## " + heading);
        if (start < 0)
        {
            throw new InvalidOperationException($"README.md has no section '## {heading}'.");
        }

        var section = new List<string>();
        bool inFence = false;
        for (int i = start + 1; i < lines.Length; i++)
        {
            if (lines[i].StartsWith("```", StringComparison.Ordinal))
            {
                inFence = !inFence;
            }
            else if (!inFence && lines[i].StartsWith("## ", StringComparison.Ordinal))
            {
                break;
            }

            section.Add(lines[i]);
        }

        return string.Join('\n', section);
    }

    /// <summary>The fenced code blocks of <paramref name="markdown"/> with their language (the word after the opening fence).</summary>
    public static IReadOnlyList<(string Language, string Code)> CodeBlocks(string markdown)
    {
        var blocks = new List<(string, string)>();
        foreach (Match m in Fence().Matches(markdown.ReplaceLineEndings("\n")))
        {
            blocks.Add((m.Groups["lang"].Value, m.Groups["code"].Value));
        }

        return blocks;
    }

    [GeneratedRegex(@"^```(?<lang>[A-Za-z#]*)[ \t]*\n(?<code>.*?)^```[ \t]*$", RegexOptions.Multiline | RegexOptions.Singleline)]
    private static partial Regex Fence();
}
