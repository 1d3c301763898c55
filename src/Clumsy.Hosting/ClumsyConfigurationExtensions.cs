using System.Buffers;
using System.Text;
using System.Text.Json;
using ClumsyCore;
using Microsoft.Extensions.Configuration;

namespace Clumsy.Hosting;

/// <summary>
/// Reads ClumsyCore's <see cref="ClumsyCore.Configuration"/> from an <see cref="IConfiguration"/> section
/// (appsettings.json, environment variables, the command line, …) through the same validation as
/// <see cref="ClumsyCore.Configuration.FromFile(string)"/>.
/// </summary>
/// <remarks>
/// <para>The section's keys are the file's keys — <c>DriveTaskInterval</c>, <c>DriveTaskTimeout</c>,
/// <c>basicSpeed</c> — matched without regard to case, as <see cref="IConfiguration"/> matches keys
/// (so <c>Clumsy__DRIVETASKINTERVAL=10</c> works); keys absent take the embedded defaults. The
/// section is turned into the JSON object a file would hold (a value that is a JSON number stays a
/// number, anything else becomes a string) and handed to
/// <see cref="ClumsyCore.Configuration.Parse(string, string)"/>: an unknown key, a value that is not a
/// number, a value out of range or a timeout not above the interval is refused with the very problem
/// lines <c>FromFile</c> gives, and the message names the providers the values came from.</para>
/// <para>Thread-safe; puts nothing in force (see <see cref="ClumsyCore.Configuration.Apply"/>).</para>
/// </remarks>
public static class ClumsyConfigurationExtensions
{
    /// <summary>The section read by default: <c>Clumsy</c> (<c>Clumsy:DriveTaskInterval</c>, <c>Clumsy__DriveTaskInterval</c>, <c>--Clumsy:DriveTaskInterval=10</c>).</summary>
    public const string DefaultSectionPath = "Clumsy";

    /// <summary>The keys <see cref="ClumsyCore.Configuration"/> knows, in their spelling.</summary>
    private static readonly string[] s_knownKeys =
        [nameof(ClumsyCore.Configuration.DriveTaskInterval), nameof(ClumsyCore.Configuration.DriveTaskTimeout), nameof(ClumsyCore.Configuration.basicSpeed)];

    /// <summary>Reads and validates the ClumsyCore configuration in <paramref name="sectionPath"/> of <paramref name="configuration"/>.</summary>
    /// <param name="configuration">The configuration (the host's root, or any section of it).</param>
    /// <param name="sectionPath">The section's path, for example <c>Clumsy</c> or <c>Vehicles:Clumsy</c>.</param>
    /// <returns>The embedded defaults overridden by the keys present; not put in force.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="configuration"/> is null.</exception>
    /// <exception cref="ArgumentException"><paramref name="sectionPath"/> is null, empty or white space.</exception>
    /// <exception cref="ConfigurationException">The section does not describe a valid configuration; the message lists every problem.</exception>
    public static ClumsyCore.Configuration GetClumsyConfiguration(this IConfiguration configuration, string sectionPath = DefaultSectionPath)
    {
        ArgumentNullException.ThrowIfNull(configuration);
        ArgumentException.ThrowIfNullOrWhiteSpace(sectionPath);
        IConfigurationSection section = configuration.GetSection(sectionPath);
        var buffer = new ArrayBufferWriter<byte>();
        var sources = new List<string>();
        using (var writer = new Utf8JsonWriter(buffer))
        {
            writer.WriteStartObject();
            foreach (IConfigurationSection child in section.GetChildren())
            {
                string key = Array.Find(s_knownKeys, k => string.Equals(k, child.Key, StringComparison.OrdinalIgnoreCase)) ?? child.Key;
                writer.WritePropertyName(key);
                WriteValue(writer, child);
                if (SourceOf(configuration, child.Path) is { } source)
                {
                    sources.Add($"{key} from {source}");
                }
            }

            writer.WriteEndObject();
        }

        string where = sources.Count == 0 ? string.Empty : " (" + string.Join("; ", sources) + ")";
        return ClumsyCore.Configuration.Parse(Encoding.UTF8.GetString(buffer.WrittenSpan), $"host configuration section '{section.Path}'{where}");
    }

    /// <summary>Writes a section as the JSON a file would hold: nested sections as objects, numbers as numbers, the rest as strings.</summary>
    private static void WriteValue(Utf8JsonWriter writer, IConfigurationSection section)
    {
        string? value = section.Value;
        if (value is null)
        {
            IConfigurationSection[] children = [.. section.GetChildren()];
            if (children.Length == 0)
            {
                writer.WriteNullValue();
                return;
            }

            writer.WriteStartObject();
            foreach (IConfigurationSection child in children)
            {
                writer.WritePropertyName(child.Key);
                WriteValue(writer, child);
            }

            writer.WriteEndObject();
            return;
        }

        if (IsJsonNumber(value))
        {
            writer.WriteRawValue(value.Trim(), skipInputValidation: false);
        }
        else
        {
            writer.WriteStringValue(value);
        }
    }

    /// <summary>Whether <paramref name="value"/> is exactly one JSON number (white space around it allowed).</summary>
    private static bool IsJsonNumber(string value)
    {
        byte[] utf8 = Encoding.UTF8.GetBytes(value);
        var reader = new Utf8JsonReader(utf8, isFinalBlock: true, state: default);
        try
        {
            return reader.Read() && reader.TokenType == JsonTokenType.Number && !reader.Read();
        }
        catch (JsonException)
        {
            return false;
        }
    }

    /// <summary>The provider that supplies <paramref name="path"/> (the last one that has it), when the configuration is a root.</summary>
    private static string? SourceOf(IConfiguration configuration, string path)
    {
        if (configuration is not IConfigurationRoot root)
        {
            return null;
        }

        foreach (IConfigurationProvider provider in root.Providers.Reverse())
        {
            if (provider.TryGet(path, out _))
            {
                return provider.ToString();
            }
        }

        return null;
    }
}
