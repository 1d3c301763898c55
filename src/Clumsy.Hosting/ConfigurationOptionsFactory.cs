using Microsoft.Extensions.Configuration;
using Microsoft.Extensions.Options;

namespace Clumsy.Hosting;

/// <summary>
/// Makes the <see cref="ClumsyCore.Configuration"/> options from the host's configuration through
/// ClumsyCore's own validation (an immutable object cannot be bound member by member): a refused
/// section throws the <see cref="ClumsyCore.ConfigurationException"/> that <c>FromFile</c> would, and
/// with <c>ValidateOnStart</c> that stops the host before anything starts. Validations added to the
/// options builder run afterwards as usual.
/// </summary>
internal sealed class ConfigurationOptionsFactory(
    IConfiguration configuration,
    ClumsyConfigurationSection section,
    IEnumerable<IConfigureOptions<ClumsyCore.Configuration>> setups,
    IEnumerable<IPostConfigureOptions<ClumsyCore.Configuration>> postConfigures,
    IEnumerable<IValidateOptions<ClumsyCore.Configuration>> validations)
    : OptionsFactory<ClumsyCore.Configuration>(setups, postConfigures, validations)
{
    /// <inheritdoc/>
    protected override ClumsyCore.Configuration CreateInstance(string name) => configuration.GetClumsyConfiguration(section.Path);
}
