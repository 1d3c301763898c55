namespace Clumsy.Hosting;

/// <summary>The configuration section ClumsyCore's configuration is read from.</summary>
/// <param name="Path">The section's path.</param>
internal sealed record ClumsyConfigurationSection(string Path);
