using ClumsyCore;
using Microsoft.Extensions.Configuration;
using Microsoft.Extensions.DependencyInjection;
using Microsoft.Extensions.Hosting;
using Microsoft.Extensions.Logging;

namespace Clumsy.Hosting.Tests;

/// <summary>
/// The vehicle in a Generic Host. The hosts run on the real-time clock with a 60 s watchdog timeout,
/// so that nothing but the host's shutdown zeroes a drive while a test runs; no assertion depends on
/// how long anything takes.
/// </summary>
public sealed class HostingTests : IDisposable
{
    private readonly HostFixture _fixture = new();

    public void Dispose() => _fixture.Dispose();

    private static IEnumerable<bool> DriveForever(PilotBase pilot)
    {
        while (true)
        {
            pilot.DObject.Set(300, 0);
            yield return true;
        }
    }

    [Theory]
    [InlineData(true)]
    [InlineData(false)]
    public async Task Shutdown_ZeroesEveryDriveBeforeAnyOtherHostedServiceStops_AndTheDriveIsZeroWhenStopAsyncReturns(bool moverFirst)
    {
        HostApplicationBuilder builder = _fixture.Builder();
        if (moverFirst)
        {
            builder.Services.AddSingleton(_fixture.Log).AddSingleton<Mover>().AddHostedService(sp => sp.GetRequiredService<Mover>());
        }

        builder.Services.AddClumsyVehicle("agv-1", _fixture.Pilot("agv-1"));
        if (!moverFirst)
        {
            builder.Services.AddSingleton(_fixture.Log).AddSingleton<Mover>().AddHostedService(sp => sp.GetRequiredService<Mover>());
        }

        using IHost host = builder.Build();
        await host.StartAsync();
        var vehicle = host.Services.GetRequiredService<ClumsyVehicle>();
        await host.Services.GetRequiredService<Mover>().Drove.WaitAsync(TimeSpan.FromSeconds(60));
        Assert.False(vehicle.Pilot.DObject.IsZero); // the mover commanded 500 mm/s
        Assert.Contains("mover drove", _fixture.Log.All);

        await host.StopAsync();

        List<string> events = _fixture.Log.All;
        int zero = events.IndexOf("zero", events.IndexOf("mover drove"));
        int moverStops = events.FindIndex(e => e.StartsWith("mover stopping", StringComparison.Ordinal));
        Assert.True(zero >= 0 && moverStops > zero, string.Join(", ", events));
        Assert.Equal("mover stopping, drive zero", events[moverStops]);
        Assert.True(vehicle.Pilot.DObject.IsZero);
        Assert.Equal(0, vehicle.Pilot.WatchdogStops); // the shutdown zeroed it, not the watchdog
        Assert.False(vehicle.Pilot.IsDisposed);

        host.Dispose();
        Assert.True(vehicle.Pilot.IsDisposed); // disposed with the host, the queue first
    }

    [Fact]
    public async Task Shutdown_StopsTheRunningRowsDriveTask_CancelsAnAsyncAction_AndSkipsWaitingRows()
    {
        HostApplicationBuilder builder = _fixture.Builder();
        builder.Services.AddClumsyVehicle("agv-1", _fixture.Pilot("agv-1"));
        using IHost host = builder.Build();
        await host.StartAsync();
        var vehicle = host.Services.GetRequiredService<ClumsyVehicle>();
        PilotBase pilot = vehicle.Pilot;
        using var driving = new ManualResetEventSlim();
        bool? zeroWhenCancelled = null;
        vehicle.Queue.Queue("drives", async ct =>
        {
            ct.Register(() => zeroWhenCancelled = pilot.DObject.IsZero);
            DriveTask.WaitDriveTaskBegin(pilot.Bind(DriveForever(pilot)), new DriveTaskOptions { Name = "forever" });
            driving.Set();

            // Not the task: the host's DriveStop ends that at once, and the action could then end with it
            // before the queue is stopped. Waiting on the token alone, only the queue's Stop() ends it.
            await Task.Delay(Timeout.Infinite, ct);
        });
        vehicle.Queue.Queue("never", () => throw new InvalidOperationException("must not run"));
        Assert.True(driving.Wait(TimeSpan.FromSeconds(60)));

        await host.StopAsync();

        QueueRowInfo row = vehicle.Queue.queueInfo[0];
        Assert.Equal(QueueItemState.Failed, row.State);
        Assert.Equal(StopReason.DriveStop, row.SafetyStop); // the host's zeroing stopped it: the queue is halted
        Assert.True(zeroWhenCancelled);
        Assert.Equal(QueueItemState.Skipped, vehicle.Queue.queueInfo[1].State);
        Assert.True(pilot.DObject.IsZero);
        Assert.Contains(_fixture.Logs.Messages, m => m.Category == "Clumsy.Hosting.ClumsyVehicle" && m.Message.Contains("every drive zeroed", StringComparison.Ordinal));
    }

    [Fact]
    public async Task Configuration_IsBoundFromJsonEnvironmentAndCommandLine_TheLastProviderWinning_AndPutInForceAtStart()
    {
        string json = Path.Combine(Path.GetTempPath(), $"clumsy-{Guid.NewGuid():N}.json");
        string prefix = $"CLUMSYTEST{Guid.NewGuid():N}_";
        await File.WriteAllTextAsync(json, """{ "Clumsy": { "DriveTaskInterval": 25, "DriveTaskTimeout": 900, "basicSpeed": 450.5 } }""");
        Environment.SetEnvironmentVariable(prefix + "CLUMSY__DRIVETASKTIMEOUT", "1200"); // keys match without regard to case
        try
        {
            var builder = Host.CreateEmptyApplicationBuilder(new HostApplicationBuilderSettings());
            builder.Configuration.AddJsonFile(json).AddEnvironmentVariables(prefix).AddCommandLine(["--Clumsy:DriveTaskInterval=10"]);
            builder.Services.AddClumsyVehicle("agv-1", _fixture.Pilot("agv-1"));
            using IHost host = builder.Build();
            Assert.Equal(ClumsyCore.Configuration.Default.DriveTaskInterval, ClumsyCore.Configuration.conf.DriveTaskInterval);

            await host.StartAsync();

            ClumsyCore.Configuration conf = ClumsyCore.Configuration.conf;
            Assert.Equal(10, conf.DriveTaskInterval);      // command line
            Assert.Equal(1200, conf.DriveTaskTimeout);     // environment
            Assert.Equal(450.5, conf.basicSpeed);          // appsettings-style JSON
            Assert.Equal(TimeSpan.FromMilliseconds(1200), host.Services.GetRequiredService<ClumsyVehicle>().Pilot.Timeout);
            await host.StopAsync();
        }
        finally
        {
            Environment.SetEnvironmentVariable(prefix + "CLUMSY__DRIVETASKTIMEOUT", null);
            File.Delete(json);
        }
    }

    [Theory]
    [InlineData("{ \"DriveTaskInterval\": 0 }")]
    [InlineData("{ \"DriveTaskInterval\": \"fast\" }")]
    [InlineData("{ \"DriveTaskInterval\": 50, \"DriveTaskTimeout\": 40 }")]
    [InlineData("{ \"basicSpeed\": 1e9 }")]
    [InlineData("{ \"DriveTaskIntervalMs\": 20 }")]
    public async Task ABadValue_StopsTheHostAtStart_WithTheProblemsFromFileGives_AndNothingStarts(string fileContent)
    {
        // What FromFile says about a file with these keys.
        string file = Path.Combine(Path.GetTempPath(), $"clumsy-{Guid.NewGuid():N}.json");
        await File.WriteAllTextAsync(file, fileContent);
        IReadOnlyList<ConfigurationProblem> expected;
        try
        {
            expected = Assert.Throws<ConfigurationException>(() => ClumsyCore.Configuration.FromFile(file)).Problems;
        }
        finally
        {
            File.Delete(file);
        }

        // The same keys, in the host's configuration (as strings, the way every provider gives them).
        var settings = new Dictionary<string, string?>();
        foreach (var p in System.Text.Json.JsonDocument.Parse(fileContent).RootElement.EnumerateObject())
        {
            settings["Clumsy:" + p.Name] = p.Value.ValueKind == System.Text.Json.JsonValueKind.String ? p.Value.GetString() : p.Value.GetRawText();
        }

        ClumsyCore.Configuration before = ClumsyCore.Configuration.conf;
        int pilotsMade = 0;
        HostApplicationBuilder builder = _fixture.Builder(settings);
        builder.Services.AddClumsyVehicle("agv-1", sp =>
        {
            pilotsMade++;
            return _fixture.Pilot("agv-1")(sp);
        });
        using IHost host = builder.Build();

        var refused = await Assert.ThrowsAsync<ConfigurationException>(() => host.StartAsync());

        Assert.Equal(expected, refused.Problems);
        Assert.StartsWith("Configuration 'host configuration section 'Clumsy' (", refused.Message, StringComparison.Ordinal);
        Assert.Contains("MemoryConfigurationProvider", refused.Message, StringComparison.Ordinal);
        foreach (ConfigurationProblem p in expected)
        {
            Assert.Contains($"\n  - {p.Key}: {p.Message}", refused.Message, StringComparison.Ordinal);
        }

        Assert.Same(before, ClumsyCore.Configuration.conf); // nothing put in force
        Assert.Equal(0, pilotsMade);                        // nothing started
    }

    [Fact]
    public void GetClumsyConfiguration_ReadsAnotherSection_AndAnEmptySectionGivesTheDefaults()
    {
        IConfiguration config = new ConfigurationBuilder().AddInMemoryCollection(new Dictionary<string, string?>
        {
            ["Vehicles:Clumsy:DriveTaskInterval"] = " 40 ",
            ["Vehicles:Clumsy:basicspeed"] = "700",
        }).Build();

        ClumsyCore.Configuration c = config.GetClumsyConfiguration("Vehicles:Clumsy");
        Assert.Equal(40, c.DriveTaskInterval);
        Assert.Equal(700, c.basicSpeed);
        Assert.Equal(ClumsyCore.Configuration.Default.DriveTaskTimeout, c.DriveTaskTimeout);
        Assert.Equal(ClumsyCore.Configuration.Default.ToString(), config.GetClumsyConfiguration().ToString());

        var nested = new ConfigurationBuilder().AddInMemoryCollection(new Dictionary<string, string?> { ["Clumsy:DriveTaskInterval:Value"] = "20" }).Build();
        Assert.Contains("expected a number but got an object", Assert.Throws<ConfigurationException>(() => nested.GetClumsyConfiguration()).Message, StringComparison.Ordinal);
        Assert.Throws<ArgumentNullException>(() => ((IConfiguration)null!).GetClumsyConfiguration());
        Assert.Throws<ArgumentException>(() => config.GetClumsyConfiguration(" "));
    }

    [Fact]
    public async Task AnotherSection_ChosenWithAddClumsyConfiguration_IsTheOneBound()
    {
        HostApplicationBuilder builder = _fixture.Builder(new Dictionary<string, string?>
        {
            ["Clumsy:DriveTaskInterval"] = "0", // would be refused: not the section in use
            ["Agv:DriveTaskInterval"] = "15",
            ["Agv:DriveTaskTimeout"] = "60000",
        });
        builder.Services.AddClumsyConfiguration("Agv");
        builder.Services.AddClumsyVehicle("agv-1", _fixture.Pilot("agv-1"));
        using IHost host = builder.Build();
        await host.StartAsync();
        Assert.Equal(15, ClumsyCore.Configuration.conf.DriveTaskInterval);
        await host.StopAsync();
    }

    [Fact]
    public async Task Logging_GoesThroughTheHostsLoggerFactory_ForTheQueueTheDriveTasksAndTheVehicle()
    {
        HostApplicationBuilder builder = _fixture.Builder();
        builder.Services.AddClumsyVehicle("agv-1", _fixture.Pilot("agv-1"));
        using IHost host = builder.Build();
        await host.StartAsync();
        Assert.Same(host.Services.GetRequiredService<ILoggerFactory>(), DriveTask.LoggerFactory);
        var vehicle = host.Services.GetRequiredService<ClumsyVehicle>();
        PilotBase pilot = vehicle.Pilot;
        vehicle.Queue.Queue("logs", () => DriveTask.WaitDriveTask(pilot.Bind(Ticks(pilot, 2)), new DriveTaskOptions { Name = "short" }), () => throw new InvalidDataException("boom"));
        await vehicle.Queue.WaitIdleAsync();
        await host.StopAsync();

        var messages = _fixture.Logs.Messages.ToList();
        Assert.Contains(messages, m => m.Category == "ClumsyCore.DriveTask" && m.Message.Contains("'short' ended", StringComparison.Ordinal));
        Assert.Contains(messages, m => m.Category == "ClumsyCore.SimpleAgvInterface" && m.Level == LogLevel.Error && m.Message.Contains("'logs'", StringComparison.Ordinal));
        Assert.Contains(messages, m => m.Category == "Clumsy.Hosting.ClumsyVehicle" && m.Message.Contains("Vehicle 'agv-1' started", StringComparison.Ordinal));
        Assert.NotSame(host.Services.GetRequiredService<ILoggerFactory>(), DriveTask.LoggerFactory); // given back when the host stopped

        static IEnumerable<bool> Ticks(PilotBase pilot, int n)
        {
            for (int i = 0; i < n; i++)
            {
                pilot.DObject.Set(100, 0);
                yield return true;
            }

            pilot.DObject.Set(0, 0);
        }
    }

    [Fact]
    public async Task SeveralVehicles_AreKeyedByName_TheFirstAlsoWithoutAKey_AndOneCanBeTheDefaultPilot()
    {
        HostApplicationBuilder builder = _fixture.Builder();
        builder.Services
            .AddClumsyVehicle("a", _fixture.Pilot("a"))
            .AddClumsyVehicle("b", _fixture.Pilot("b"), o => o.IsDefaultPilot = true);
        Assert.Throws<ArgumentException>(() => builder.Services.AddClumsyVehicle("b", _fixture.Pilot("b")));
        using IHost host = builder.Build();
        await host.StartAsync();

        Assert.Equal("a", host.Services.GetRequiredService<ClumsyVehicle>().Pilot.Name);
        Assert.Equal("b", host.Services.GetRequiredKeyedService<ClumsyVehicle>("b").Pilot.Name);
        Assert.Same(host.Services.GetRequiredKeyedService<ClumsyVehicle>("b").Pilot, PilotBase.Default);
        Assert.Same(host.Services.GetRequiredKeyedService<ClumsyVehicle>("a"), host.Services.GetRequiredService<ClumsyVehicle>());

        await host.StopAsync();
        Assert.Null(PilotBase.Default);
    }

    [Fact]
    public async Task AVirtualClockRegisteredFirst_IsTheOneThePilotFactoryGets()
    {
        VirtualClock clock = DriveClock.CreateVirtual();
        HostApplicationBuilder builder = _fixture.Builder();
        builder.Services.AddSingleton<DriveClock>(clock);
        builder.Services.AddClumsyVehicle("sim", _fixture.Pilot("sim"));
        using IHost host = builder.Build();
        await host.StartAsync();
        var vehicle = host.Services.GetRequiredService<ClumsyVehicle>();
        Assert.Same(clock, vehicle.Clock);
        Assert.Same(clock, vehicle.Queue.Clock);
        vehicle.Queue.Queue("sleeps", async ct => await Task.Delay(TimeSpan.FromSeconds(30), clock.AsTimeProvider(), ct));
        await vehicle.Queue.WaitIdleAsync(); // 30 s of virtual time, at once
        Assert.True(clock.Now >= TimeSpan.FromSeconds(30));
        await host.StopAsync();
    }

    [Fact]
    public void Arguments_AreChecked()
    {
        var services = new ServiceCollection();
        Assert.Throws<ArgumentNullException>(() => ((IServiceCollection)null!).AddClumsyVehicle("a", _ => null!));
        Assert.Throws<ArgumentException>(() => services.AddClumsyVehicle(" ", _ => null!));
        Assert.Throws<ArgumentNullException>(() => services.AddClumsyVehicle("a", null!));
        Assert.Throws<ArgumentException>(() => services.AddClumsyConfiguration(""));
    }

    [Fact]
    public async Task APilotFactoryReturningNull_FailsTheStartWithAClearMessage()
    {
        HostApplicationBuilder builder = _fixture.Builder();
        builder.Services.AddClumsyVehicle("agv-1", _ => null!);
        using IHost host = builder.Build();
        var e = await Assert.ThrowsAsync<InvalidOperationException>(() => host.StartAsync());
        Assert.Contains("pilot factory of Clumsy vehicle 'agv-1' returned null", e.Message, StringComparison.Ordinal);
    }

    [Fact]
    public async Task ABadQueueStopTimeout_IsRefusedAtStart()
    {
        HostApplicationBuilder builder = _fixture.Builder();
        builder.Services.AddClumsyVehicle("agv-1", _fixture.Pilot("agv-1"), o => o.QueueStopTimeout = TimeSpan.FromHours(1));
        using IHost host = builder.Build();
        var e = await Assert.ThrowsAsync<Microsoft.Extensions.Options.OptionsValidationException>(() => host.StartAsync());
        Assert.Contains("QueueStopTimeout must be between 0 and 10 minutes", e.Message, StringComparison.Ordinal);
    }
}
