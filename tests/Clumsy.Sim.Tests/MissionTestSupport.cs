using System.Text.Json;
using Clumsy.Sim.Missions;

namespace Clumsy.Sim.Tests;

/// <summary>Helpers for the mission runner tests: the repository's mission files, temporary folders, output checks.</summary>
internal static class MissionTestSupport
{
    private static readonly byte[] s_pngSignature = [0x89, (byte)'P', (byte)'N', (byte)'G', 0x0D, 0x0A, 0x1A, 0x0A];

    /// <summary>The repository's missions/ folder, found upwards from the test binaries.</summary>
    public static string MissionsFolder
    {
        get
        {
            for (DirectoryInfo? d = new(AppContext.BaseDirectory); d is not null; d = d.Parent)
            {
                string candidate = Path.Combine(d.FullName, "missions");
                if (File.Exists(Path.Combine(d.FullName, "Clumsy.slnx")) && Directory.Exists(candidate))
                {
                    return candidate;
                }
            }

            throw new DirectoryNotFoundException("The repository's missions/ folder was not found above " + AppContext.BaseDirectory);
        }
    }

    /// <summary>A repository mission file.</summary>
    public static string MissionFile(string name) => Path.Combine(MissionsFolder, name);

    /// <summary>Runs a mission in virtual time into a fresh output folder.</summary>
    public static (MissionResult Result, string Output, string Folder) RunVirtual(string? missionPath, TempFolder temp, int? seed = null, string folderName = "out")
    {
        string folder = Path.Combine(temp.Path, folderName);
        var writer = new StringWriter();
        MissionResult result = MissionRunner.Run(
            new MissionRunOptions { MissionPath = missionPath, VirtualTime = true, OutputDirectory = folder, Seed = seed },
            writer);
        return (result, writer.ToString(), folder);
    }

    /// <summary>Asserts that <paramref name="path"/> is a PNG file of a non-trivial size.</summary>
    public static void AssertPng(string path)
    {
        Assert.True(File.Exists(path), $"{path} was not written");
        byte[] bytes = File.ReadAllBytes(path);
        Assert.True(bytes.Length > 10_000, $"{path} is only {bytes.Length} bytes");
        Assert.Equal(s_pngSignature, bytes[..8]);

        // The IHDR chunk follows the signature: width and height, big-endian.
        int width = (bytes[16] << 24) | (bytes[17] << 16) | (bytes[18] << 8) | bytes[19];
        int height = (bytes[20] << 24) | (bytes[21] << 16) | (bytes[22] << 8) | bytes[23];
        Assert.True(width >= 800 && height >= 500, $"{path} is {width}×{height}");
    }

    /// <summary>The keys of a tick record of run.jsonl, in order.</summary>
    public static readonly string[] TickKeys = ["record", "timeMs", "row", "action", "phase", "x", "y", "heading", "readX", "readY", "readHeading", "cmdSpeed", "cmdAngle", "speed", "steering", "latenessUs", "xtrack"];

    /// <summary>Parses run.jsonl: every line one JSON object with a <c>record</c> field.</summary>
    public static List<JsonElement> ReadRunLog(string path)
    {
        var records = new List<JsonElement>();
        foreach (string line in ReadLinesShared(path))
        {
            using JsonDocument doc = JsonDocument.Parse(line);
            Assert.Equal(JsonValueKind.Object, doc.RootElement.ValueKind);
            Assert.Equal(JsonValueKind.String, doc.RootElement.GetProperty("record").ValueKind);
            records.Add(doc.RootElement.Clone());
        }

        return records;
    }

    /// <summary>
    /// Parses a complete run.jsonl: one header record first, one end record last, tick and stop
    /// records between; every tick with the keys of <see cref="TickKeys"/>.
    /// </summary>
    public static RunLogFile ReadCompleteRunLog(string path)
    {
        List<JsonElement> records = ReadRunLog(path);
        Assert.True(records.Count >= 2, $"{path} has {records.Count} records");
        Assert.Equal("header", Kind(records[0]));
        Assert.Equal("end", Kind(records[^1]));
        var ticks = new List<JsonElement>();
        var stops = new List<JsonElement>();
        foreach (JsonElement r in records.Skip(1).SkipLast(1))
        {
            switch (Kind(r))
            {
                case "tick":
                    Assert.Equal(TickKeys, r.EnumerateObject().Select(p => p.Name));
                    ticks.Add(r);
                    break;
                case "stop":
                    stops.Add(r);
                    break;
                default:
                    Assert.Fail($"unexpected record between the header and the end: {r}");
                    break;
            }
        }

        return new RunLogFile(records[0], ticks, stops, records[^1]);
    }

    /// <summary>The kind of a run.jsonl record.</summary>
    public static string Kind(JsonElement record) => record.GetProperty("record").GetString()!;

    /// <summary>The records of the whole lines of a file still being written (the last line may be half written).</summary>
    public static List<JsonElement> ReadWholeLines(string path)
    {
        byte[] bytes;
        using (var stream = new FileStream(path, FileMode.Open, FileAccess.Read, FileShare.ReadWrite | FileShare.Delete))
        using (var copy = new MemoryStream())
        {
            stream.CopyTo(copy);
            bytes = copy.ToArray();
        }

        int end = Array.LastIndexOf(bytes, (byte)'\n');
        var records = new List<JsonElement>();
        foreach (string line in System.Text.Encoding.UTF8.GetString(bytes, 0, end + 1).Split('\n', StringSplitOptions.RemoveEmptyEntries))
        {
            using JsonDocument doc = JsonDocument.Parse(line);
            records.Add(doc.RootElement.Clone());
        }

        return records;
    }

    /// <summary>The lines of a file that may still be open for writing by another thread or process.</summary>
    public static List<string> ReadLinesShared(string path)
    {
        using var stream = new FileStream(path, FileMode.Open, FileAccess.Read, FileShare.ReadWrite | FileShare.Delete);
        using var reader = new StreamReader(stream);
        var lines = new List<string>();
        while (reader.ReadLine() is { } line)
        {
            lines.Add(line);
        }

        return lines;
    }
}

/// <summary>A complete run.jsonl, by kind of record.</summary>
/// <param name="Header">The header record.</param>
/// <param name="Ticks">The tick records, in order.</param>
/// <param name="Stops">The stop records, in order.</param>
/// <param name="End">The end record.</param>
internal sealed record RunLogFile(JsonElement Header, List<JsonElement> Ticks, List<JsonElement> Stops, JsonElement End);

/// <summary>A temporary folder, deleted on dispose.</summary>
internal sealed class TempFolder : IDisposable
{
    public TempFolder()
    {
        Path = System.IO.Path.Combine(System.IO.Path.GetTempPath(), "clumsy-sim-tests", Guid.NewGuid().ToString("N"));
        Directory.CreateDirectory(Path);
    }

    public string Path { get; }

    /// <summary>Writes a file in the folder and returns its path.</summary>
    public string Write(string name, string content)
    {
        string path = System.IO.Path.Combine(Path, name);
        File.WriteAllText(path, content);
        return path;
    }

    public void Dispose()
    {
        try
        {
            Directory.Delete(Path, recursive: true);
        }
        catch (IOException)
        {
            // Best effort: a leftover temp folder does no harm.
        }
    }
}
