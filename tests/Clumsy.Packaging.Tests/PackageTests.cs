using System.Diagnostics;
using System.Globalization;
using System.IO.Compression;
using System.Reflection.Metadata;
using System.Reflection.PortableExecutable;
using System.Text;
using System.Text.Json;
using System.Text.RegularExpressions;
using System.Xml.Linq;
using Xunit.Abstractions;

namespace Clumsy.Packaging.Tests;

/// <summary>
/// The packages as a user gets them (issue 16): metadata, symbols and no machine path in them; the
/// README's "One complete sample" built and run in a new console project against the packed folder
/// alone; the <c>clumsy</c> tool installed from it and run.
/// </summary>
public sealed partial class PackageTests(PackedFeed feed, ITestOutputHelper log) : IClassFixture<PackedFeed>
{
    private static readonly TimeSpan s_step = TimeSpan.FromMinutes(5);

    [Fact]
    public void EveryProject_IsOnePackage_OneVersion_WithMetadataReadmeAndSymbols()
    {
        log.WriteLine($"dotnet pack of {feed.SourceProjects.Count} projects: {feed.PackTime.TotalSeconds:0.0} s");
        foreach (string file in Directory.GetFiles(feed.Feed).Order(StringComparer.Ordinal))
        {
            log.WriteLine($"  {Path.GetFileName(file)}  {new FileInfo(file).Length / 1024.0:#,0.0} KiB");
        }

        Assert.Equal(feed.SourceProjects.Count, feed.Nupkgs.Count);
        // The one place the version comes from: VersionPrefix in the root Directory.Build.props.
        string prefix = XDocument.Load(Path.Combine(feed.RepoRoot, "Directory.Build.props")).Descendants("VersionPrefix").Single().Value;
        Assert.Equal($"{prefix}-{feed.VersionSuffix}", feed.Version);
        string readme = File.ReadAllText(Path.Combine(feed.RepoRoot, "README.md"));
        foreach (string nupkg in feed.Nupkgs)
        {
            (string id, string version, XElement metadata) = PackedFeed.ReadNuspec(nupkg);
            Assert.True(version == feed.Version, $"{id} is {version}, ClumsyCore {feed.Version}: one version for every package");
            Assert.Equal("MIT", PackedFeed.Value(metadata, "license"));
            Assert.Equal("expression", (string?)metadata.Elements().Single(e => e.Name.LocalName == "license").Attribute("type"));
            Assert.False(string.IsNullOrWhiteSpace(PackedFeed.Value(metadata, "description")), id + ": description");
            Assert.False(string.IsNullOrWhiteSpace(PackedFeed.Value(metadata, "tags")), id + ": tags");
            Assert.False(string.IsNullOrWhiteSpace(PackedFeed.Value(metadata, "authors")), id + ": authors");
            Assert.Equal("README.md", PackedFeed.Value(metadata, "readme"));

            // Every dependency on another Clumsy package is on this very version.
            foreach (XElement dependency in metadata.Descendants().Where(e => e.Name.LocalName == "dependency"))
            {
                string depId = (string)dependency.Attribute("id")!;
                if (depId.StartsWith("Clumsy", StringComparison.OrdinalIgnoreCase))
                {
                    Assert.Equal(feed.Version, (string?)dependency.Attribute("version"));
                }
            }

            using ZipArchive zip = ZipFile.OpenRead(nupkg);
            string packedReadme = Read(zip.GetEntry("README.md") ?? throw new InvalidOperationException(id + " has no README.md"));
            Assert.DoesNotMatch(ImageLine(), packedReadme); // images are relative paths a package page cannot show
            Assert.Contains("## One complete sample", packedReadme, StringComparison.Ordinal);
            Assert.Equal(
                string.Join('\n', readme.ReplaceLineEndings("\n").Split('\n').Where(l => !ImageLine().IsMatch(l) && l.Length > 0)),
                string.Join('\n', packedReadme.ReplaceLineEndings("\n").Split('\n').Where(l => l.Length > 0)));

            string snupkg = Path.ChangeExtension(nupkg, ".snupkg");
            Assert.True(File.Exists(snupkg), id + ": no symbol package");
            using ZipArchive symbols = ZipFile.OpenRead(snupkg);
            foreach (ZipArchiveEntry dll in OwnAssemblies(zip))
            {
                string pdb = Path.ChangeExtension(dll.FullName, ".pdb");
                Assert.True(symbols.GetEntry(pdb) is not null, $"{id}: {pdb} is not in the .snupkg");
            }
        }
    }

    [Fact]
    public void Packages_EmbedNoPathOfThisMachine()
    {
        byte[] repo = Encoding.UTF8.GetBytes(feed.RepoRoot);
        byte[] temp = Encoding.UTF8.GetBytes(feed.Root);
        int checkedAssemblies = 0;
        foreach (string nupkg in feed.Nupkgs)
        {
            using ZipArchive zip = ZipFile.OpenRead(nupkg);
            using ZipArchive symbols = ZipFile.OpenRead(Path.ChangeExtension(nupkg, ".snupkg"));
            foreach (ZipArchiveEntry entry in zip.Entries.Concat(symbols.Entries))
            {
                byte[] bytes = ReadBytes(entry);
                Assert.True(bytes.AsSpan().IndexOf(repo) < 0, $"{Path.GetFileName(nupkg)}: {entry.FullName} contains {feed.RepoRoot}");
                Assert.True(bytes.AsSpan().IndexOf(temp) < 0, $"{Path.GetFileName(nupkg)}: {entry.FullName} contains {feed.Root}");
            }

            foreach (ZipArchiveEntry dll in OwnAssemblies(zip))
            {
                using var pe = new PEReader(new MemoryStream(ReadBytes(dll)));
                DebugDirectoryEntry codeView = pe.ReadDebugDirectory().Single(d => d.Type == DebugDirectoryEntryType.CodeView);
                string pdbPath = pe.ReadCodeViewDebugDirectoryData(codeView).Path;
                Assert.True(pdbPath.StartsWith("/_/", StringComparison.Ordinal), $"{dll.FullName}: its PDB path is {pdbPath}");

                ZipArchiveEntry pdb = symbols.GetEntry(Path.ChangeExtension(dll.FullName, ".pdb"))!;
                using var provider = MetadataReaderProvider.FromPortablePdbStream(new MemoryStream(ReadBytes(pdb)));
                MetadataReader reader = provider.GetMetadataReader();
                Assert.NotEmpty(reader.Documents);
                foreach (DocumentHandle handle in reader.Documents)
                {
                    string name = reader.GetString(reader.GetDocument(handle).Name);
                    Assert.True(name.StartsWith("/_/", StringComparison.Ordinal), $"{pdb.FullName}: source path {name}");
                }

                checkedAssemblies++;
            }
        }

        Assert.True(checkedAssemblies >= feed.Nupkgs.Count, $"only {checkedAssemblies} assemblies checked");
    }

    [Fact]
    public void ReadmeSample_BuildsAndRuns_AgainstTheFolderOfPackagesAlone()
    {
        string readme = File.ReadAllText(Path.Combine(feed.RepoRoot, "README.md"));
        string section = Readme.Section(readme, "One complete sample");
        IReadOnlyList<(string Language, string Code)> blocks = Readme.CodeBlocks(section);
        string sample = Assert.Single(blocks, b => b.Language == "csharp").Code;
        string[] addPackages =
        [
            .. blocks.Where(b => b.Language == "bash").SelectMany(b => b.Code.Split('\n'))
                .Select(l => l.Split('#')[0].Trim())
                .Where(l => l.StartsWith("dotnet add package ", StringComparison.Ordinal)),
        ];
        Assert.NotEmpty(addPackages);

        string project = Path.Combine(feed.Root, "sample");
        Directory.CreateDirectory(project);
        AssertNoBuildFilesAbove(project);
        feed.WriteNugetConfig(project);
        var clock = Stopwatch.StartNew();
        Step(project, "new", "console", "--name", "ReadmeSample", "--output", project, "--no-restore");

        // The README's own commands, with this run's version (a pre-release, which they would not pick by themselves).
        foreach (string add in addPackages)
        {
            string[] words = add.Split(' ', StringSplitOptions.RemoveEmptyEntries);
            Step(project, [.. words.Skip(1), "--version", feed.Version]);
        }

        File.WriteAllText(Path.Combine(project, "Program.cs"), sample);
        CommandResult build = Step(project, "build", "-c", "Release", "--disable-build-servers", "-nologo");
        Assert.Matches(@"(?m)^\s*0 Warning\(s\)", build.Stdout); // the README's sample compiles without a warning

        // The Clumsy packages came from the folder, as packages: no project of the repository, no other cache.
        using (JsonDocument assets = JsonDocument.Parse(File.ReadAllText(Path.Combine(project, "obj", "project.assets.json"))))
        {
            var libraries = assets.RootElement.GetProperty("libraries").EnumerateObject().ToList();
            Assert.DoesNotContain(libraries, l => l.Value.GetProperty("type").GetString() != "package");
            string[] clumsy = [.. libraries.Where(l => l.Name.StartsWith("Clumsy", StringComparison.OrdinalIgnoreCase)).Select(l => l.Name)];
            Assert.Contains($"ClumsyCore/{feed.Version}", clumsy);
            Assert.Contains($"Clumsy.Sim/{feed.Version}", clumsy);
            foreach (string library in clumsy)
            {
                string metadata = Path.Combine(feed.Packages, library.ToLowerInvariant(), ".nupkg.metadata");
                Assert.True(File.Exists(metadata), $"{library} was not restored into this run's packages folder");
                using JsonDocument m = JsonDocument.Parse(File.ReadAllText(metadata));
                Assert.Equal(Path.GetFullPath(feed.Feed).TrimEnd('/'), Path.GetFullPath(m.RootElement.GetProperty("source").GetString()!).TrimEnd('/'));
            }
        }

        CommandResult run = Dotnet.Exec(Dotnet.Executable, [Path.Combine(project, "bin", "Release", "net10.0", "ReadmeSample.dll")], project, TimeSpan.FromMinutes(3), feed.Environment);
        if (run.ExitCode != 0 && run.Both.Contains("was stopped by the SecurityCheck watchdog", StringComparison.Ordinal))
        {
            // The sample runs in real time with the default 300 ms watchdog; a CI machine loaded by the other test projects
            // can stall it that long, and the watchdog then does its job. Once more, and only for that: any other failure fails.
            log.WriteLine($"the sample's watchdog stopped it (a stalled machine), run again:\n{run.Both}");
            run = Dotnet.Exec(Dotnet.Executable, [Path.Combine(project, "bin", "Release", "net10.0", "ReadmeSample.dll")], project, TimeSpan.FromMinutes(3), feed.Environment);
        }

        log.WriteLine($"the sample (new, add, build, run: {clock.Elapsed.TotalSeconds:0.0} s) printed:\n{run.Both}");
        Assert.True(run.ExitCode == 0, $"the sample exited {run.ExitCode}:\n{run.Both}");
        Match result = SampleResult().Match(run.Stdout);
        Assert.True(result.Success, "unexpected output:\n" + run.Stdout);
        double x = double.Parse(result.Groups["x"].Value, CultureInfo.InvariantCulture);
        double y = double.Parse(result.Groups["y"].Value, CultureInfo.InvariantCulture);
        Assert.True(Math.Abs(x) < 100 && Math.Abs(y) < 100, $"the vehicle ended at ({x}, {y}) mm, not back at the start");
    }

    [Fact]
    public void TheSimulatorsProject_StillRunsTheProgram_WithItsArguments()
    {
        // "dotnet run --project src/Clumsy.Sim -- fleet" was the simulator's command before the program
        // moved to src/Clumsy.Cli; the library's project forwards to it (RunCommand), arguments and all.
        // The tests' build has built both; the user's own NuGet cache (no feed environment): nothing restores anew.
        CommandResult r = Dotnet.Run(feed.RepoRoot, s_step, new Dictionary<string, string>(), "run", "--no-build", "--project", "src/Clumsy.Sim", "--", "fleet", "--help");
        log.WriteLine(r.Both);
        Assert.True(r.ExitCode == 0, Dotnet.Tail(r.Both));
        foreach (string word in new[] { "fleet", "--broker-port", "--vehicles", "--virtual-time" })
        {
            Assert.Contains(word, r.Stdout, StringComparison.Ordinal);
        }
    }

    [Fact]
    public void Tool_InstallsFromTheFolder_AndRunsTheDefaultMission()
    {
        string folder = Path.Combine(feed.Root, "tool");
        string tools = Path.Combine(folder, "bin");
        Directory.CreateDirectory(folder);
        feed.WriteNugetConfig(folder);
        Step(folder, "tool", "install", "clumsy", "--tool-path", tools, "--version", feed.Version, "--configfile", Path.Combine(folder, "nuget.config"));

        string clumsy = Path.Combine(tools, OperatingSystem.IsWindows() ? "clumsy.exe" : "clumsy");
        Assert.True(File.Exists(clumsy), $"no {clumsy}");
        var environment = new Dictionary<string, string>(feed.Environment)
        {
            // The tool's launcher finds the runtime the tests run on.
            ["DOTNET_ROOT"] = Path.GetDirectoryName(Path.GetFullPath(ResolveDotnet()))!,
        };

        CommandResult help = Dotnet.Exec(clumsy, ["--help"], folder, TimeSpan.FromMinutes(1), environment);
        log.WriteLine(help.Both);
        Assert.Equal(0, help.ExitCode);
        foreach (string word in new[] { "clumsy [command] [options]", "--mission", "--virtual-time", "--seed", "--out", "fleet" })
        {
            Assert.Contains(word, help.Stdout, StringComparison.Ordinal);
        }

        CommandResult fleetHelp = Dotnet.Exec(clumsy, ["fleet", "--help"], folder, TimeSpan.FromMinutes(1), environment);
        Assert.Equal(0, fleetHelp.ExitCode);
        Assert.Contains("--broker", fleetHelp.Stdout, StringComparison.Ordinal);

        // The default mission, in virtual time: the plots need SkiaSharp's native library from the tool package.
        string output = Path.Combine(folder, "out");
        CommandResult mission = Dotnet.Exec(clumsy, ["--virtual-time", "--out", output], folder, TimeSpan.FromMinutes(3), environment);
        log.WriteLine(mission.Both);
        Assert.Equal(0, mission.ExitCode);
        Assert.Contains("4 of 4 rows Done", mission.Stdout, StringComparison.Ordinal);
        foreach (string file in new[] { "run.jsonl", "trajectory.png", "timing.png" })
        {
            Assert.True(new FileInfo(Path.Combine(output, file)).Length > 0, file + " was not written");
        }
    }

    /// <summary>Runs a dotnet command that must succeed.</summary>
    private CommandResult Step(string folder, params string[] args)
    {
        var clock = Stopwatch.StartNew();
        CommandResult r = Dotnet.Run(folder, s_step, feed.Environment, args);
        log.WriteLine($"dotnet {string.Join(' ', args)}: exit {r.ExitCode}, {clock.Elapsed.TotalSeconds:0.0} s");
        Assert.True(r.ExitCode == 0, $"dotnet {string.Join(' ', args)} exited {r.ExitCode}:\n{Dotnet.Tail(r.Both)}");
        return r;
    }

    /// <summary>No build file of a folder above would change what the new project builds.</summary>
    private void AssertNoBuildFilesAbove(string folder)
    {
        Assert.False(PackedFeed.IsUnder(folder, feed.RepoRoot), $"{folder} is inside the repository");
        for (DirectoryInfo? d = new DirectoryInfo(folder).Parent; d is not null; d = d.Parent)
        {
            foreach (string name in new[] { "Directory.Build.props", "Directory.Build.targets", "Directory.Packages.props" })
            {
                Assert.False(File.Exists(Path.Combine(d.FullName, name)), $"{Path.Combine(d.FullName, name)} would apply to the sample project");
            }
        }
    }

    /// <summary>The assemblies of this repository in a package (third-party ones bundled in the tool are not ours to check).</summary>
    private static IEnumerable<ZipArchiveEntry> OwnAssemblies(ZipArchive zip) =>
        zip.Entries.Where(e => e.FullName.EndsWith(".dll", StringComparison.OrdinalIgnoreCase)
                               && Path.GetFileName(e.FullName).StartsWith("Clumsy", StringComparison.OrdinalIgnoreCase));

    private static string ResolveDotnet()
    {
        if (Path.IsPathRooted(Dotnet.Executable))
        {
            return new FileInfo(Dotnet.Executable).ResolveLinkTarget(returnFinalTarget: true)?.FullName ?? Dotnet.Executable;
        }

        foreach (string dir in (Environment.GetEnvironmentVariable("PATH") ?? string.Empty).Split(Path.PathSeparator))
        {
            string candidate = Path.Combine(dir, "dotnet");
            if (File.Exists(candidate))
            {
                return new FileInfo(candidate).ResolveLinkTarget(returnFinalTarget: true)?.FullName ?? candidate;
            }
        }

        throw new FileNotFoundException("dotnet is not on PATH");
    }

    private static string Read(ZipArchiveEntry entry) => Encoding.UTF8.GetString(ReadBytes(entry)).TrimStart('\uFEFF');

    private static byte[] ReadBytes(ZipArchiveEntry entry)
    {
        using Stream s = entry.Open();
        using var m = new MemoryStream();
        s.CopyTo(m);
        return m.ToArray();
    }

    [GeneratedRegex(@"^!\[[^\]]*\]\([^)]*\)\s*$", RegexOptions.Multiline)]
    private static partial Regex ImageLine();

    [GeneratedRegex(@"stopped_reason 0, the vehicle at \((?<x>-?[0-9]+), (?<y>-?[0-9]+)\) mm")]
    private static partial Regex SampleResult();
}
