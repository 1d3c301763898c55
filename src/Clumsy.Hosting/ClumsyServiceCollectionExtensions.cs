using Clumsy.Hosting;
using ClumsyCore;
using Microsoft.Extensions.DependencyInjection.Extensions;
using Microsoft.Extensions.Hosting;
using Microsoft.Extensions.Logging;
using Microsoft.Extensions.Options;

namespace Microsoft.Extensions.DependencyInjection;

/// <summary>Adds Clumsy vehicles and ClumsyCore's configuration to a host's services.</summary>
/// <remarks>
/// <para><b>What a vehicle gets.</b> <see cref="AddClumsyVehicle"/> registers a <see cref="ClumsyVehicle"/>
/// (the pilot your factory makes, and a <see cref="SimpleAgvInterface"/> queue on its clock) as a keyed
/// singleton under its name — the first vehicle added also without a key — and a hosted service that
/// runs it: when the host starts, before any hosted service's <c>StartAsync</c>, it puts the bound
/// configuration in force, routes DriveTask logging to the host's <see cref="ILoggerFactory"/> and
/// creates the vehicle (the pilot's watchdog and the queue's thread start then); when the host begins
/// to stop, before any hosted service's <c>StopAsync</c>, it zeroes every drive
/// (<see cref="PilotBase.DriveStop"/>) and stops the queue (the running action's token cancelled, waiting
/// rows skipped), waits for the queue, and zeroes once more after every hosted service has stopped.</para>
/// <para><b>Configuration.</b> ClumsyCore's <see cref="ClumsyCore.Configuration"/> is one per process:
/// it is bound from the section <c>Clumsy</c> of the host's <see cref="Configuration.IConfiguration"/>
/// (appsettings.json, environment variables <c>Clumsy__DriveTaskInterval</c>, the command line
/// <c>--Clumsy:DriveTaskInterval=10</c>) unless <see cref="AddClumsyConfiguration"/> names another, read
/// once when the host starts, and validated at start: a bad value stops the host with the
/// <see cref="ConfigurationException"/> <see cref="ClumsyCore.Configuration.FromFile(string)"/> would throw.</para>
/// <para><b>Clock.</b> The pilot factory chooses the clock; <see cref="DriveClock"/> is registered as
/// <see cref="DriveClock.RealTime"/> unless the application registered one before (a
/// <see cref="VirtualClock"/> for a simulation).</para>
/// <para><b>Threads.</b> Call these while building the host, from one thread.</para>
/// </remarks>
public static class ClumsyServiceCollectionExtensions
{
    /// <summary>
    /// Binds ClumsyCore's <see cref="ClumsyCore.Configuration"/> from <paramref name="sectionPath"/> of the
    /// host's configuration, validated when the host starts (<c>ValidateOnStart</c>). Called by
    /// <see cref="AddClumsyVehicle"/> with the section <c>Clumsy</c> unless called before it.
    /// </summary>
    /// <param name="services">The host's services.</param>
    /// <param name="sectionPath">The configuration section; default <c>Clumsy</c>.</param>
    /// <returns>The options builder, for more validation.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="services"/> is null.</exception>
    /// <exception cref="ArgumentException"><paramref name="sectionPath"/> is null, empty or white space.</exception>
    public static OptionsBuilder<ClumsyCore.Configuration> AddClumsyConfiguration(this IServiceCollection services, string sectionPath = ClumsyConfigurationExtensions.DefaultSectionPath)
    {
        ArgumentNullException.ThrowIfNull(services);
        ArgumentException.ThrowIfNullOrWhiteSpace(sectionPath);
        services.RemoveAll<ClumsyConfigurationSection>();
        services.AddSingleton(new ClumsyConfigurationSection(sectionPath));
        services.TryAddTransient<IOptionsFactory<ClumsyCore.Configuration>, ConfigurationOptionsFactory>();
        return services.AddOptions<ClumsyCore.Configuration>().ValidateOnStart();
    }

    /// <summary>
    /// Adds a vehicle named <paramref name="name"/>, whose pilot <paramref name="createPilot"/> makes when
    /// the host starts, and the hosted service that runs it (see <see cref="ClumsyServiceCollectionExtensions"/>).
    /// </summary>
    /// <param name="services">The host's services.</param>
    /// <param name="name">The vehicle's name: its service key (<c>[FromKeyedServices("agv-1")] ClumsyVehicle</c>); give the pilot the same name.</param>
    /// <param name="createPilot">
    /// Makes the pilot, for example <c>sp =&gt; new SimulatedVehicle("agv-1", sp.GetRequiredService&lt;DriveClock&gt;())</c>;
    /// called once, on the thread that starts the host. The vehicle owns and disposes what it returns.
    /// </param>
    /// <param name="configure">Sets the vehicle's <see cref="ClumsyVehicleOptions"/>; null for the defaults.</param>
    /// <returns><paramref name="services"/>.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="services"/> or <paramref name="createPilot"/> is null.</exception>
    /// <exception cref="ArgumentException"><paramref name="name"/> is empty, or a vehicle of that name was added already.</exception>
    public static IServiceCollection AddClumsyVehicle(this IServiceCollection services, string name, Func<IServiceProvider, PilotBase> createPilot, Action<ClumsyVehicleOptions>? configure = null)
    {
        ArgumentNullException.ThrowIfNull(services);
        ArgumentException.ThrowIfNullOrWhiteSpace(name);
        ArgumentNullException.ThrowIfNull(createPilot);
        if (services.Any(d => d.IsKeyedService && d.ServiceType == typeof(ClumsyVehicle) && Equals(d.ServiceKey, name)))
        {
            throw new ArgumentException($"A Clumsy vehicle named '{name}' was added already; every vehicle of a host needs a name of its own.", nameof(name));
        }

        if (!services.Any(d => d.ServiceType == typeof(ClumsyConfigurationSection)))
        {
            services.AddClumsyConfiguration();
        }

        services.TryAddSingleton(DriveClock.RealTime);
        OptionsBuilder<ClumsyVehicleOptions> options = services.AddOptions<ClumsyVehicleOptions>(name);
        if (configure is not null)
        {
            options.Configure(configure);
        }

        options
            .Validate(o => o.QueueStopTimeout >= TimeSpan.Zero && o.QueueStopTimeout <= TimeSpan.FromMinutes(10), $"Vehicle '{name}': QueueStopTimeout must be between 0 and 10 minutes.")
            .ValidateOnStart();
        services.AddKeyedSingleton(name, (sp, _) => CreateVehicle(sp, name, createPilot));
        services.TryAddSingleton(sp => sp.GetRequiredKeyedService<ClumsyVehicle>(name)); // the first vehicle, without a key
        services.AddSingleton<IHostedService>(sp => new ClumsyVehicleService(name, sp));
        return services;
    }

    private static ClumsyVehicle CreateVehicle(IServiceProvider services, string name, Func<IServiceProvider, PilotBase> createPilot)
    {
        PilotBase pilot = createPilot(services)
            ?? throw new InvalidOperationException($"The pilot factory of Clumsy vehicle '{name}' returned null.");
        try
        {
            var queue = new SimpleAgvInterface(pilot, services.GetRequiredService<ILoggerFactory>().CreateLogger<SimpleAgvInterface>());
            return new ClumsyVehicle(name, pilot, queue);
        }
        catch
        {
            pilot.Dispose();
            throw;
        }
    }
}
