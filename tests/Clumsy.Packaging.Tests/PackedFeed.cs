using System.Diagnostics;
using System.Globalization;
using System.IO.Compression;
using System.Xml.Linq;

namespace Clumsy.Packaging.Tests;

/// <summary>
/// Every src/ project packed once for the tests of a run, into a folder that stands for a package feed.
/// </summary>
/// <remarks>
/// <para>Packed with a version of its own (<c>0.1.0-packtest.TIME</c>), so that a package of the same
/// version can be in no cache on the machine: whatever resolves it can only have taken it from this
/// folder. The projects are packed as CI packs them (Release, <c>ContinuousIntegrationBuild</c>), into
/// their own artifacts folder, so the repository's bin/ and obj/ (and the builds that use them) are
/// left alone. That folder is inside the repository (under <c>artifacts/</c>, ignored by git) because
/// deterministic paths map the repository, and what is built outside it would keep its path.</para>
/// <para>The programs that use the packages live in a temporary folder outside the repository, so
/// that none of the repository's Directory.Build.props, Directory.Packages.props or nuget.config
/// apply to them. Both folders are deleted at the end.</para>
/// </remarks>
public sealed class PackedFeed : IDisposable
{
    /// <summary>The NuGet source of the machine, used for everything but the Clumsy packages.</summary>
    private const string DefaultSource = "https://api.nuget.org/v3/index.json";

    /// <summary>Creates the folders and packs; throws with the end of dotnet pack's output when packing fails.</summary>
    public PackedFeed()
    {
        RepoRoot = FindRepoRoot();
        string id = Guid.NewGuid().ToString("N")[..12];
        Root = Path.Combine(Path.GetTempPath(), "clumsy-packaging-" + id);
        if (IsUnder(Root, RepoRoot))
        {
            throw new InvalidOperationException($"The temporary folder {Root} is inside the repository {RepoRoot}: set TMPDIR elsewhere.");
        }

        Artifacts = Path.Combine(RepoRoot, "artifacts", "packaging-tests", id);
        Feed = Path.Combine(Root, "feed");
        Packages = Path.Combine(Root, "packages");
        Directory.CreateDirectory(Feed);
        Directory.CreateDirectory(Artifacts);
        VersionSuffix = "packtest." + DateTime.UtcNow.ToString("yyyyMMddHHmmssfff", CultureInfo.InvariantCulture);
        Environment = new Dictionary<string, string>
        {
            // NuGet's global packages folder for everything these tests run: this run's own, deleted with it.
            ["NUGET_PACKAGES"] = Packages,
        };

        // Only the src/ projects: a solution of them, so that one restore and one build serve them all.
        SourceProjects = [.. Directory.GetFiles(Path.Combine(RepoRoot, "src"), "*.csproj", SearchOption.AllDirectories).Order(StringComparer.Ordinal)];
        string solution = Path.Combine(Artifacts, "packages.slnx");
        File.WriteAllText(
            solution,
            new XElement(
                "Solution",
                SourceProjects.Select(p => new XElement("Project", new XAttribute("Path", Path.GetRelativePath(Artifacts, p).Replace('\\', '/'))))).ToString());

        var clock = Stopwatch.StartNew();
        CommandResult pack = Dotnet.Run(
            RepoRoot,
            TimeSpan.FromMinutes(10),
            Environment,
            "pack",
            solution,
            "-c",
            "Release",
            "-o",
            Feed,
            "--disable-build-servers",
            "-nologo",
            "-p:VersionSuffix=" + VersionSuffix,
            "-p:ContinuousIntegrationBuild=true",
            "-p:ArtifactsPath=" + Artifacts);
        PackTime = clock.Elapsed;
        PackLog = pack.Both;
        if (pack.ExitCode != 0)
        {
            throw new InvalidOperationException($"dotnet pack exited {pack.ExitCode}:\n{Dotnet.Tail(pack.Both)}");
        }

        Nupkgs = [.. Directory.GetFiles(Feed, "*.nupkg").Order(StringComparer.Ordinal)];
        Version = ReadNuspec(Nupkgs.Single(p => Path.GetFileName(p).StartsWith("ClumsyCore.", StringComparison.Ordinal))).Version;
    }

    /// <summary>The repository (the folder of Clumsy.slnx above the test binaries).</summary>
    public string RepoRoot { get; }

    /// <summary>This run's temporary folder, outside the repository.</summary>
    public string Root { get; }

    /// <summary>The packages: a folder that stands for a package feed.</summary>
    public string Feed { get; }

    /// <summary>NuGet's global packages folder for this run.</summary>
    public string Packages { get; }

    /// <summary>Where dotnet pack built (inside the repository, ignored by git).</summary>
    public string Artifacts { get; }

    /// <summary>This run's pre-release label.</summary>
    public string VersionSuffix { get; }

    /// <summary>The version of the packages (ClumsyCore's).</summary>
    public string Version { get; }

    /// <summary>The environment of every command the tests run.</summary>
    public IReadOnlyDictionary<string, string> Environment { get; }

    /// <summary>Every project under src/.</summary>
    public IReadOnlyList<string> SourceProjects { get; }

    /// <summary>The .nupkg files packed (not the .snupkg).</summary>
    public IReadOnlyList<string> Nupkgs { get; }

    /// <summary>How long dotnet pack took.</summary>
    public TimeSpan PackTime { get; }

    /// <summary>What dotnet pack printed.</summary>
    public string PackLog { get; }

    /// <summary>The machine's global packages folder (read-only here: third-party packages come from it when it has them).</summary>
    public static string MachinePackages =>
        System.Environment.GetEnvironmentVariable("NUGET_PACKAGES") is { Length: > 0 } p
            ? p
            : Path.Combine(System.Environment.GetFolderPath(System.Environment.SpecialFolder.UserProfile), ".nuget", "packages");

    /// <summary>The id, version and XML of a package's nuspec.</summary>
    public static (string Id, string Version, XElement Metadata) ReadNuspec(string nupkg)
    {
        using ZipArchive zip = ZipFile.OpenRead(nupkg);
        ZipArchiveEntry entry = zip.Entries.Single(e => !e.FullName.Contains('/', StringComparison.Ordinal) && e.FullName.EndsWith(".nuspec", StringComparison.OrdinalIgnoreCase));
        using Stream s = entry.Open();
        XElement metadata = XDocument.Load(s).Root!.Elements().Single(e => e.Name.LocalName == "metadata");
        return (Value(metadata, "id"), Value(metadata, "version"), metadata);
    }

    /// <summary>A child element's text, or "" when it is missing.</summary>
    public static string Value(XElement parent, string name) => parent.Elements().FirstOrDefault(e => e.Name.LocalName == name)?.Value ?? string.Empty;

    /// <summary>
    /// Writes a nuget.config in <paramref name="folder"/> whose sources are this feed and the machine's
    /// own source, with the Clumsy packages mapped to the feed alone; NuGet's packages go to this run's
    /// folder, third-party ones may come from the machine's cache.
    /// </summary>
    public void WriteNugetConfig(string folder)
    {
        var clumsy = new XElement("packageSource", new XAttribute("key", "clumsy-feed"));
        foreach (string pattern in new[] { "ClumsyCore", "Clumsy.*", "clumsy" })
        {
            clumsy.Add(new XElement("package", new XAttribute("pattern", pattern)));
        }

        var sources = new XElement("packageSources", new XElement("clear"), Add("clumsy-feed", Feed));
        var mapping = new XElement("packageSourceMapping", clumsy);
        int n = 0;
        foreach (string source in MachineSources())
        {
            string key = "machine-" + n++.ToString(CultureInfo.InvariantCulture);
            sources.Add(Add(key, source));
            mapping.Add(new XElement("packageSource", new XAttribute("key", key), new XElement("package", new XAttribute("pattern", "*"))));
        }

        var config = new XElement(
            "configuration",
            new XElement("config", Add("globalPackagesFolder", Packages)),
            sources,
            new XElement("fallbackPackageFolders", new XElement("clear"), Add("machine", MachinePackages)),
            mapping);
        File.WriteAllText(Path.Combine(folder, "nuget.config"), config.ToString());

        static XElement Add(string key, string value) => new("add", new XAttribute("key", key), new XAttribute("value", value));
    }

    /// <summary>The package sources of the machine's own NuGet.Config (normally nuget.org), without local folders.</summary>
    private static List<string> MachineSources()
    {
        string config = Path.Combine(System.Environment.GetFolderPath(System.Environment.SpecialFolder.UserProfile), ".nuget", "NuGet", "NuGet.Config");
        var sources = new List<string>();
        if (File.Exists(config))
        {
            XElement? list = XDocument.Load(config).Root?.Element("packageSources");
            foreach (XElement add in list?.Elements("add") ?? [])
            {
                if ((string?)add.Attribute("value") is { } value && value.StartsWith("http", StringComparison.OrdinalIgnoreCase))
                {
                    sources.Add(value);
                }
            }
        }

        return sources.Count > 0 ? sources : [DefaultSource];
    }

    /// <summary>Whether <paramref name="path"/> is <paramref name="folder"/> or inside it.</summary>
    public static bool IsUnder(string path, string folder)
    {
        string p = Path.GetFullPath(path).TrimEnd(Path.DirectorySeparatorChar) + Path.DirectorySeparatorChar;
        string f = Path.GetFullPath(folder).TrimEnd(Path.DirectorySeparatorChar) + Path.DirectorySeparatorChar;
        return p.StartsWith(f, StringComparison.Ordinal);
    }

    /// <inheritdoc/>
    public void Dispose()
    {
        Delete(Root);
        Delete(Artifacts);
        foreach (string parent in new[] { Path.GetDirectoryName(Artifacts)!, Path.Combine(RepoRoot, "artifacts") })
        {
            try
            {
                if (Directory.Exists(parent) && !Directory.EnumerateFileSystemEntries(parent).Any())
                {
                    Directory.Delete(parent);
                }
            }
            catch (IOException)
            {
                // another run's folder appeared beside ours
            }
        }
    }

    private static void Delete(string folder)
    {
        try
        {
            if (Directory.Exists(folder))
            {
                Directory.Delete(folder, recursive: true);
            }
        }
        catch (Exception ex) when (ex is IOException or UnauthorizedAccessException)
        {
            // Leftovers in the temporary folder do no harm; the next run uses new names.
        }
    }

    private static string FindRepoRoot()
    {
        for (DirectoryInfo? d = new(AppContext.BaseDirectory); d is not null; d = d.Parent)
        {
            if (File.Exists(Path.Combine(d.FullName, "Clumsy.slnx")))
            {
                return d.FullName;
            }
        }

        throw new DirectoryNotFoundException("Clumsy.slnx was not found above " + AppContext.BaseDirectory);
    }
}
